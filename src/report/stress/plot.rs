//! PNG plots: an error against one swept key, one line per solver (the median) with a
//! 5–95% band, trials of grid points that share the key's value pooled.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::output::OutputError;
use crate::stress::{SOLVERS, TrialResult, bands, key_values};

static FONT: Once = Once::new();

/// DejaVu Sans, shipped in `assets/` (its licence beside it), so plots need no system fonts.
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
        // invariant: the shipped font file is valid TrueType
        if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_err() {
            unreachable!("the shipped font is valid TrueType");
        }
    });
}

fn plot_error(path: &Path, e: Box<dyn std::error::Error>) -> OutputError {
    OutputError::Plot { path: path.to_path_buf(), message: e.to_string() }
}

const COLORS: [RGBColor; 4] =
    [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

/// Translation error (mm) against `key`.
pub fn error_vs_key(path: &Path, trials: &[TrialResult], key: &str) -> Result<(), OutputError> {
    let tmp = crate::output::temporary_beside(path);
    if let Err(e) = draw(&tmp, trials, key) {
        let _ = std::fs::remove_file(&tmp);
        return Err(plot_error(path, e));
    }
    crate::output::commit(&tmp, path)
}

fn draw(path: &Path, trials: &[TrialResult], key: &str) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let xs = key_values(trials, key);
    let series: Vec<Vec<(f64, f64, f64, f64)>> = SOLVERS.iter().map(|s| bands(trials, key, *s)).collect();
    let (x0, x1) = match (xs.first(), xs.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (a - 0.5, a + 0.5),
        _ => (0.0, 1.0),
    };
    let y1 = series.iter().flatten().map(|p| p.3).fold(0.0, f64::max).max(1e-3) * 1.1;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Calibration translation error vs {key}"), ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, 0.0..y1)?;
    chart.configure_mesh().x_desc(key).y_desc("translation error (mm), median and 5-95% band").draw()?;
    for (i, (s, pts)) in SOLVERS.iter().zip(&series).enumerate() {
        let c = COLORS[i];
        if pts.len() > 1 {
            let band: Vec<(f64, f64)> =
                pts.iter().map(|p| (p.0, p.1)).chain(pts.iter().rev().map(|p| (p.0, p.3))).collect();
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.12).filled())))?;
        }
        chart
            .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.2)), c.stroke_width(2)))?
            .label(s.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.2), 3, c.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// The empirical distribution of the translation error (mm) over all trials, one line per
/// solver: for a campaign over seeds alone, where there is no key to plot against.
pub fn error_cdf(path: &Path, trials: &[TrialResult]) -> Result<(), OutputError> {
    let series: Vec<(String, Vec<f64>)> = SOLVERS
        .iter()
        .map(|s| {
            let v = trials.iter().filter_map(|t| t.solvers.get(s).map(|e| e.translation_mm)).collect();
            (s.name().to_string(), v)
        })
        .collect();
    let title = format!("Calibration translation error over {} trials", trials.len());
    let tmp = crate::output::temporary_beside(path);
    if let Err(e) = draw_cdfs(&tmp, &title, &series) {
        let _ = std::fs::remove_file(&tmp);
        return Err(plot_error(path, e));
    }
    crate::output::commit(&tmp, path)
}

/// The distributions of the refined translation error (mm) of several campaigns, one line
/// each (`(label, errors)`), for `stress compare`.
pub fn compare_cdf(path: &Path, series: &[(String, Vec<f64>)]) -> Result<(), OutputError> {
    let tmp = crate::output::temporary_beside(path);
    if let Err(e) = draw_cdfs(&tmp, "Refined translation error by campaign", series) {
        let _ = std::fs::remove_file(&tmp);
        return Err(plot_error(path, e));
    }
    crate::output::commit(&tmp, path)
}

/// Empirical distributions of translation errors (mm), one labelled line each.
fn draw_cdfs(path: &Path, title: &str, series: &[(String, Vec<f64>)]) -> Result<(), Box<dyn std::error::Error>> {
    register_font();
    let x1 = series.iter().flat_map(|(_, v)| v.iter().copied()).fold(0.0, f64::max).max(1e-3) * 1.05;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x1, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("translation error (mm)")
        .y_desc("fraction of trials with at most this error")
        .draw()?;
    const MORE: [RGBColor; 4] =
        [RGBColor(255, 127, 14), RGBColor(140, 86, 75), RGBColor(23, 190, 207), RGBColor(127, 127, 127)];
    for (i, (label, v)) in series.iter().enumerate() {
        let c = if i < COLORS.len() { COLORS[i] } else { MORE[(i - COLORS.len()) % MORE.len()] };
        let mut v = v.clone();
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1) as f64;
        let steps = v.iter().enumerate().flat_map(|(k, x)| [(*x, k as f64 / n), (*x, (k + 1) as f64 / n)]);
        chart
            .draw_series(LineSeries::new(steps, c.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
