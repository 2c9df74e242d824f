//! The report of `handclasp validate`: one row per experiment, measured against predicted
//! (the table on stdout, the rows as JSON).

use crate::validate::{Report, ToleranceKind};

/// The table `validate` prints on stdout.
pub fn validate_table(r: &Report) -> String {
    let mut s = format!("validate {}:\n", r.scene);
    s.push_str("  experiment          axis   measured    predicted   unit   tolerance      result\n");
    for e in &r.experiments {
        let tol = match e.tolerance_kind {
            ToleranceKind::Relative => format!("{:.0}% rel", e.tolerance * 100.0),
            ToleranceKind::Absolute => {
                // three decimals at most: 1, 0.05, 0.072
                let t = format!("{:.3}", e.tolerance);
                format!("{} abs", t.trim_end_matches('0').trim_end_matches('.'))
            }
        };
        s.push_str(&format!(
            "  {:<19} {:<5} {:>10.4} {:>12.4}   {:<6} {:<14} {}\n",
            e.name,
            e.axis.map_or("-".to_string(), |a| a.to_string()),
            e.measured,
            e.predicted,
            e.unit,
            tol,
            if e.pass { "pass" } else { "FAIL" }
        ));
    }
    s
}

/// `validate --json`: the rows (experiment ids, axes and units by name), pretty-printed.
pub fn validate_json(r: &Report) -> Result<String, serde_json::Error> {
    Ok(serde_json::to_string_pretty(r)? + "\n")
}
