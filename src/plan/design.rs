//! Optimal clasp design: the predicted covariance of the calibration from a set of clasps,
//! its scalar criteria, and the selection of N clasps from candidates.
//!
//! Model. Clasp i's residual `r_i = p_A - (R p_B + t)` has the Jacobian `J_i` of
//! [`crate::calib::clasp_jacobian`] (base rotation and translation, then the kinematic
//! parameters estimated) and `J_u,i` for the parameters not estimated. Its noise has
//! covariance `S_i = Q_i diag(s^2) Q_i^T + J_A S_q J_A^T + R J_B S_q J_B^T R^T`: the clasp's
//! misalignment (`s` per axis of B's clasp frame `Q_i`) and the encoder noise through both
//! arms' positional Jacobians. The estimator is least squares with unit weights (the
//! `refined` method, whose robust weights are 1 for inliers), so its covariance is the
//! sandwich
//!
//! `C = A^-1 (B + G S_u G^T) A^-1`, `A = sum J_i^T J_i`, `B = sum J_i^T S_i J_i`,
//! `G = sum J_i^T J_u,i`,
//!
//! plus `A^-1 G_c S_c G_c^T A^-1` for a constant offset of the clasp centre along B's clasp
//! axes (`S_c`: its variances; `G_c = sum J_i^T J_c,i`, `J_c,i = R Q_B,i`): a systematic
//! misalignment (or a tool-centre error) that the base cannot absorb, and
//! with `S_u` the prior's variances of the parameters not estimated (the model-error term of
//! [`crate::calib::identify`]); without a prior `G S_u G^T` is zero and, for isotropic
//! noise, `C` is the Cramér–Rao bound `(sum J_i^T S_i^-1 J_i)^-1`.
//!
//! Units. The criteria compare unlike parameters, so each is measured in its own yardstick:
//! the base rotation in the scene's rotation tolerance, the translation in its translation
//! tolerance, a kinematic parameter in its prior sigma. Then
//! - `d`: minimise `log det C` (the volume of the confidence ellipsoid; unit-free ranking),
//! - `a`: minimise `trace C` (the mean squared error in tolerances),
//! - `e`: minimise the largest eigenvalue of `C` (the worst direction),
//! - `o4`: maximise the noise amplification index `l_min / sqrt(l_max)` of the information
//!   `M = C^-1` (Nahvi and Hollerbach 1996; `s_min^2 / s_max` of the weighted Jacobian).
//!
//! Selection is greedy (the clasp that improves the criterion most, from those already made)
//! followed by exchange passes (Fedorov: swap a chosen clasp for a candidate while that
//! improves it), repeated from a few seeded random starts, with a ridge of 1e-9 of the mean information so the first picks, too few to
//! determine the parameters, are ranked.

use nalgebra::{DMatrix, Matrix3, Matrix6};

/// What the selection optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// D-optimal: the smallest confidence-ellipsoid volume.
    D,
    /// A-optimal: the smallest mean variance.
    A,
    /// E-optimal: the smallest worst-direction variance.
    E,
    /// The largest noise amplification index.
    O4,
}

impl Criterion {
    /// Every criterion.
    pub const ALL: [Criterion; 4] = [Criterion::D, Criterion::A, Criterion::E, Criterion::O4];

    /// The short name (`d`, `a`, `e`, `o4`).
    pub fn name(self) -> &'static str {
        match self {
            Criterion::D => "d",
            Criterion::A => "a",
            Criterion::E => "e",
            Criterion::O4 => "o4",
        }
    }

    /// The scene's name (`d-optimal`, ...).
    pub fn scene_name(self) -> &'static str {
        match self {
            Criterion::D => "d-optimal",
            Criterion::A => "a-optimal",
            Criterion::E => "e-optimal",
            Criterion::O4 => "o4",
        }
    }
}

impl std::str::FromStr for Criterion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Criterion::ALL
            .into_iter()
            .find(|c| c.name() == s || c.scene_name() == s)
            .ok_or_else(|| format!("`{s}` is not a criterion (d, a, e, o4)"))
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One clasp's rows in the design's units.
#[derive(Debug, Clone)]
pub struct Rows {
    /// `J_i` with its columns in yardsticks (3 x P).
    pub j: DMatrix<f64>,
    /// `J_u,i` times the prior sigmas (3 x U): the model error then has unit covariance.
    pub ju: DMatrix<f64>,
    /// The residual's derivative in a constant offset of the clasp centre along B's clasp
    /// axes, times its sigmas (3 x 3): the clasp's systematic misalignment.
    pub jc: DMatrix<f64>,
    /// `S_i` (m^2).
    pub noise: Matrix3<f64>,
}

/// The running sums of a clasp set.
#[derive(Debug, Clone)]
pub struct Sums {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    g: DMatrix<f64>,
    gc: DMatrix<f64>,
    n: usize,
}

impl Sums {
    /// No clasps, `p` estimated and `u` unestimated parameters.
    pub fn new(p: usize, u: usize) -> Sums {
        Sums {
            a: DMatrix::zeros(p, p),
            b: DMatrix::zeros(p, p),
            g: DMatrix::zeros(p, u),
            gc: DMatrix::zeros(p, 3),
            n: 0,
        }
    }

    /// With one more clasp.
    pub fn add(&mut self, r: &Rows) {
        self.accumulate(r, 1.0);
        self.n += 1;
    }

    /// With one clasp less.
    pub fn remove(&mut self, r: &Rows) {
        self.accumulate(r, -1.0);
        self.n -= 1;
    }

    fn accumulate(&mut self, r: &Rows, sign: f64) {
        let jt = r.j.transpose() * sign;
        self.a += &jt * &r.j;
        self.b += &jt * r.noise * &r.j;
        self.g += &jt * &r.ju;
        self.gc += &jt * &r.jc;
    }

    /// Number of clasps.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The covariance in yardsticks, `ridge` added to `A`, in three parts: the clasps' random
    /// noise, the clasp's systematic offset, and the prior's kinematic errors; `None` when `A`
    /// cannot be inverted.
    pub fn covariance(&self, ridge: f64) -> Option<Parts> {
        let p = self.a.nrows();
        let a = &self.a + DMatrix::identity(p, p) * ridge;
        let inv = a.cholesky()?.inverse();
        let noise = &inv * &self.b * &inv;
        let offset = &inv * (&self.gc * self.gc.transpose()) * &inv;
        let model =
            if self.g.ncols() > 0 { &inv * (&self.g * self.g.transpose()) * &inv } else { DMatrix::zeros(p, p) };
        Some(Parts { noise, offset, model })
    }

    /// The criterion's value (lower is better) at `ridge`; `+inf` where undefined.
    pub fn score(&self, criterion: Criterion, ridge: f64) -> f64 {
        let Some(parts) = self.covariance(ridge) else { return f64::INFINITY };
        let c = parts.noise + parts.offset + parts.model;
        let c = (&c + c.transpose()) * 0.5;
        match criterion {
            Criterion::A => c.trace(),
            Criterion::D => match c.clone().cholesky() {
                Some(l) => 2.0 * l.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
                None => f64::INFINITY,
            },
            Criterion::E => c.symmetric_eigenvalues().max(),
            Criterion::O4 => {
                let e = c.symmetric_eigenvalues();
                let (lmin, lmax) = (e.min(), e.max());
                if lmin <= 0.0 {
                    return f64::INFINITY;
                }
                // information eigenvalues 1/lmax (smallest) and 1/lmin (largest)
                -(1.0 / lmax) / (1.0 / lmin).sqrt()
            }
        }
    }
}

/// A design covariance (yardsticks) by source.
#[derive(Debug, Clone)]
pub struct Parts {
    /// The clasps' random misalignment and the encoders.
    pub noise: DMatrix<f64>,
    /// The clasp's constant offset.
    pub offset: DMatrix<f64>,
    /// The prior's kinematic errors of the parameters not estimated.
    pub model: DMatrix<f64>,
}

/// The ridge for a candidate pool: 1e-9 of its mean information per parameter.
pub fn ridge_for(rows: &[Rows]) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    let p = rows[0].j.ncols().max(1);
    let mean: f64 = rows.iter().map(|r| r.j.norm_squared()).sum::<f64>() / rows.len() as f64;
    1e-9 * mean / p as f64
}

/// Chooses `n` of `rows` (indices), starting from the clasps already made (`made`), so that
/// chosen points keep apart (`apart(i, j)`; `apart(i, i)` says whether `i` may be chosen at
/// all): greedy, then exchange passes; the exchange is
/// repeated from [`RESTARTS`] seeded random starts too (single swaps can stall in a local
/// optimum) and the best set is kept. Fewer than `n` when the pool runs out.
pub fn select(
    rows: &[Rows],
    made: &Sums,
    n: usize,
    criterion: Criterion,
    apart: &dyn Fn(usize, usize) -> bool,
) -> Vec<usize> {
    use rand::{Rng, SeedableRng};
    let ridge = ridge_for(rows);
    let allowed = |k: usize, chosen: &[usize], skip: Option<usize>| {
        !chosen.contains(&k) && chosen.iter().enumerate().all(|(m, &c)| Some(m) == skip || apart(k, c))
    };
    // greedy
    let mut sums = made.clone();
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    while chosen.len() < n {
        let mut best: Option<(usize, f64)> = None;
        for (k, row) in rows.iter().enumerate() {
            // `apart(k, k)`: whether k may be chosen at all (the first pick is checked against
            // nothing else; an excluded candidate picked first blocked every other)
            if !allowed(k, &chosen, None) || (chosen.is_empty() && !apart(k, k)) {
                continue;
            }
            sums.add(row);
            let s = sums.score(criterion, ridge);
            sums.remove(row);
            if best.is_none_or(|(_, b)| s < b) {
                best = Some((k, s));
            }
        }
        let Some((k, _)) = best else { break };
        sums.add(&rows[k]);
        chosen.push(k);
    }
    let mut best_set = exchange(rows, made, chosen, criterion, ridge, &allowed);
    let mut best_score = score_of(rows, made, &best_set, criterion, ridge);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5e1ec7);
    for _ in 0..RESTARTS {
        let mut start: Vec<usize> = Vec::with_capacity(best_set.len());
        for _try in 0..50 * best_set.len().max(1) {
            if start.len() == best_set.len() {
                break;
            }
            let k = rng.random_range(0..rows.len());
            if allowed(k, &start, None) {
                start.push(k);
            }
        }
        if start.len() < best_set.len() {
            continue;
        }
        let set = exchange(rows, made, start, criterion, ridge, &allowed);
        let s = score_of(rows, made, &set, criterion, ridge);
        if s < best_score {
            best_score = s;
            best_set = set;
        }
    }
    best_set
}

/// Random restarts of the exchange beside the greedy start.
pub const RESTARTS: usize = 12;

fn score_of(rows: &[Rows], made: &Sums, set: &[usize], criterion: Criterion, ridge: f64) -> f64 {
    let mut s = made.clone();
    for &k in set {
        s.add(&rows[k]);
    }
    s.score(criterion, ridge)
}

/// Whether candidate `k` may join `chosen` (in place of its `skip`-th member).
type Allowed<'a> = dyn Fn(usize, &[usize], Option<usize>) -> bool + 'a;

/// Exchange passes from `chosen`: swap a chosen clasp for the candidate that improves the
/// criterion most, while one does (at most 8 passes).
fn exchange(
    rows: &[Rows],
    made: &Sums,
    mut chosen: Vec<usize>,
    criterion: Criterion,
    ridge: f64,
    allowed: &Allowed,
) -> Vec<usize> {
    let mut sums = made.clone();
    for &k in &chosen {
        sums.add(&rows[k]);
    }
    for _pass in 0..8 {
        let mut improved = false;
        for m in 0..chosen.len() {
            let current = sums.score(criterion, ridge);
            let out = chosen[m];
            sums.remove(&rows[out]);
            let mut best: Option<(usize, f64)> = None;
            for (k, row) in rows.iter().enumerate() {
                if k == out || !allowed(k, &chosen, Some(m)) {
                    continue;
                }
                sums.add(row);
                let s = sums.score(criterion, ridge);
                sums.remove(row);
                if s < current - 1e-9 * current.abs().max(1e-12) && best.is_none_or(|(_, b)| s < b) {
                    best = Some((k, s));
                }
            }
            match best {
                Some((k, _)) => {
                    sums.add(&rows[k]);
                    chosen[m] = k;
                    improved = true;
                }
                None => sums.add(&rows[out]),
            }
        }
        if !improved {
            break;
        }
    }
    chosen
}

/// The base transform's predicted 1-sigma (real units) from the design covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Noise part of the base block (rotation rad, translation m; rows as the calibration's).
    pub noise: Matrix6<f64>,
    /// The clasp's constant offset's part.
    pub clasp_offset: Matrix6<f64>,
    /// The prior's kinematic errors' part (zero without a prior).
    pub model_error: Matrix6<f64>,
}

impl Prediction {
    /// From the design covariance in yardsticks, `scale` the first six yardsticks.
    pub fn from_design(parts: &Parts, scale: &[f64]) -> Prediction {
        let base = |m: &DMatrix<f64>| Matrix6::from_fn(|i, j| m[(i, j)] * scale[i] * scale[j]);
        Prediction { noise: base(&parts.noise), clasp_offset: base(&parts.offset), model_error: base(&parts.model) }
    }

    /// The random noise part's 1-sigma: translation (mm, per axis of base A) and rotation
    /// (deg, per axis), and their root sums of squares (the Cramér–Rao bound).
    pub fn noise_1sigma(&self) -> Sigma {
        Sigma::of(&self.noise)
    }

    /// The clasps' whole misalignment: random and offset.
    pub fn clasp_1sigma(&self) -> Sigma {
        Sigma::of(&(self.noise + self.clasp_offset))
    }

    /// Everything: with the prior's kinematic errors.
    pub fn total_1sigma(&self) -> Sigma {
        Sigma::of(&(self.noise + self.clasp_offset + self.model_error))
    }
}

/// A base transform's 1-sigma.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sigma {
    /// Per axis (mm).
    pub translation_mm: [f64; 3],
    /// Per axis (deg).
    pub rotation_deg: [f64; 3],
    /// Root sum of squares (mm): the expected translation error's RMS.
    pub translation_rss_mm: f64,
    /// Root sum of squares (deg).
    pub rotation_rss_deg: f64,
}

impl Sigma {
    fn of(c: &Matrix6<f64>) -> Sigma {
        let t: [f64; 3] = std::array::from_fn(|i| c[(3 + i, 3 + i)].max(0.0).sqrt() * 1e3);
        let r: [f64; 3] = std::array::from_fn(|i| c[(i, i)].max(0.0).sqrt().to_degrees());
        Sigma {
            translation_mm: t,
            rotation_deg: r,
            translation_rss_mm: t.iter().map(|x| x * x).sum::<f64>().sqrt(),
            rotation_rss_deg: r.iter().map(|x| x * x).sum::<f64>().sqrt(),
        }
    }
}
