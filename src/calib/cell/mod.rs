//! Cells of two or more robots: every base frame at once from the clasps of every pair, with
//! loop and edge checks that catch a bad pair.
//!
//! The clasp graph has one node per robot and one edge per pair that clasps (the gripper
//! robot, the probe robot, its clasp point pairs). Each edge alone gives a pairwise
//! calibration ([`calibrate`], `probe_from_gripper`). The joint solution finds every
//! `reference_from_base` at once:
//!
//! 1. **Start**: a spanning tree of the graph from the reference robot (breadth first, a
//!    robot's edges with the most clasps first), composing the pairwise closed forms.
//! 2. **Joint fit**: one robust least-squares problem over all bases (a pose graph whose edges
//!    are point pairs): clasp c of edge (probe p, gripper g) has the residual
//!    `r_c = X_p p_c^p - X_g p_c^g` in the reference frame, weighted by the edge's noise
//!    (`1 / sigma_e^2`, `sigma_e` its pairwise residual scale, or the stated sensor sigma)
//!    and Huber's loss on `|r_c| / sigma_e`; Levenberg–Marquardt over 6 parameters per robot
//!    but the reference (the calibration core's convention: `R <- Exp(omega) R`, `t <- t + dt`,
//!    both in the reference frame). The covariance of all bases is the M-estimator's
//!    sandwich; each base's 6x6 block and every cross-covariance are kept.
//! 3. **Beside it**: the *direct* result of a robot (its pairwise calibration with the
//!    reference, where they clasp) and the *chained* one (the pairwise results composed along
//!    the shortest path from the reference that avoids a direct edge: pair-by-pair practice).
//!
//! **Loop checks**: for each fundamental cycle of the spanning tree (a cycle basis), the
//! pairwise results composed around the loop should be the identity. Its misclosure
//! `m = (log R, t)` (rad, m; in the loop's first robot's frame) has the first-order
//! covariance `C = sum_e J_e C_e J_e^T` from the pairwise covariances `C_e` (plus a stated
//! per-edge systematic term), with `J_e` by central differences; `chi2 = m^T C^-1 m` has 6
//! degrees of freedom under the hypothesis that every pair is right; the loop is
//! inconsistent when its p-value is below [`CellOptions::loop_alpha`].
//!
//! **Edge checks**: per edge, its weighted residual sum after the joint fit
//! `ss_e = sum_c u_c |r_c|^2` against its share of the fit's redundancy
//! `dof_e = sum_c (3 - tr H_cc)` (`H` the joint fit's hat matrix; the shares sum to
//! `3 N - 6 (R - 1)`): with a stated sensor sigma a chi-square test, otherwise an F test of the
//! edge's scale against the other edges' pooled one (equal noise on every pair is the
//! hypothesis; one bad edge cannot hide in the scale it is judged by), flagged only where its
//! scale is also [`EDGE_SCALE_RATIO`] times the others'. A wrong tool centre point of a robot whose tool turns between clasps
//! shows here, in the edge's own residuals, as well as in the loops.
//!
//! **Suspect edge**: when a loop or an edge fails, each edge is left out in turn and the rest
//! checked again (loops of the remaining graph, a joint refit and its edge checks); the edge
//! whose removal lets the rest agree is named. Where several would (a single loop has nothing
//! left to check once one of its edges is gone, and the residuals may not tell its pairs
//! apart), none is named and the candidates are listed.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, Vector3};

mod checks;
mod graph;
mod identify;
mod joint;
mod se3;

use checks::{Swing, check_loop, edge_checks, edge_sums, overall_scale};
use graph::{bfs, compose, cycle_basis, slot, step};
pub use identify::{CellIdentifyStep, IdentifiedEdge, identify_step};
use joint::joint_fit;

use super::refine::{HUBER_DEFAULT, Loss};
use super::{CalibError, CalibOptions, Calibration, ClaspPair, calibrate, estimate};

/// One pair of robots that clasps: the gripper robot closes on the probe robot's probe.
#[derive(Debug, Clone)]
pub struct CellEdge {
    /// Index of the gripper robot in [`CellProblem::robots`].
    pub gripper: usize,
    /// Index of the probe robot.
    pub probe: usize,
    /// The clasps: `p_in_a` in the probe robot's base, `p_in_b` in the gripper robot's (the
    /// two-robot convention: A holds the probe, B the gripper).
    pub pairs: Vec<ClaspPair>,
}

/// The robots of a cell and the clasps of its pairs.
#[derive(Debug, Clone)]
pub struct CellProblem {
    /// Robot names, in the cell's order.
    pub robots: Vec<String>,
    /// The robot every base is given relative to.
    pub reference: usize,
    /// The pairs that clasp.
    pub edges: Vec<CellEdge>,
    /// What the robots' unestimated kinematic errors do to the clasp points, when a prior is
    /// stated: its share then enters every loop's and base's covariance.
    pub prior: Option<CellPrior>,
}

/// A kinematic prior over every robot's parameters, as the clasp points see it.
#[derive(Debug, Clone, Default)]
pub struct CellPrior {
    /// 1-sigma of each parameter (a global index over all robots' parameters).
    pub sigma: Vec<f64>,
    /// Per edge, per clasp: the derivatives of its probe point (probe base) and of its gripper
    /// point (gripper base) with respect to the parameters that move them (index, m per unit).
    pub derivatives: Vec<Vec<ClaspDerivatives>>,
}

/// The derivatives of one clasp's two points with respect to kinematic parameters.
#[derive(Debug, Clone, Default)]
pub struct ClaspDerivatives {
    /// `d p_in_a / d theta_j` for the probe robot's parameters `j`.
    pub probe: Vec<(usize, Vector3<f64>)>,
    /// `d p_in_b / d theta_j` for the gripper robot's parameters `j`.
    pub gripper: Vec<(usize, Vector3<f64>)>,
}

impl CellPrior {
    /// The problem's points moved by `scale` sigmas of parameter `j`.
    fn moved(&self, problem: &CellProblem, j: usize, scale: f64) -> Vec<CellEdge> {
        let step = self.sigma[j] * scale;
        problem
            .edges
            .iter()
            .enumerate()
            .map(|(e, edge)| {
                let mut edge = edge.clone();
                for (c, d) in edge.pairs.iter_mut().zip(&self.derivatives[e]) {
                    for (k, v) in &d.probe {
                        if *k == j {
                            c.p_in_a += v * step;
                        }
                    }
                    for (k, v) in &d.gripper {
                        if *k == j {
                            c.p_in_b += v * step;
                        }
                    }
                }
                edge
            })
            .collect()
    }

    /// Whether parameter `j` moves any point of edge `e`.
    fn touches(&self, e: usize, j: usize) -> bool {
        self.derivatives[e].iter().any(|d| d.probe.iter().chain(&d.gripper).any(|(k, _)| *k == j))
    }
}

/// How to calibrate a cell.
#[derive(Debug, Clone, Copy)]
pub struct CellOptions {
    /// The pairwise calibrations (method, stated noise, plausibility bound): their estimates
    /// start the joint fit and their covariances enter the loop checks.
    pub pairwise: CalibOptions,
    /// The joint fit's loss on `|r| / sigma_e`.
    pub loss: Loss,
    /// A loop is inconsistent when its chi-square p-value is below this.
    pub loop_alpha: f64,
    /// An edge is flagged when its chi-square p-value is below this.
    pub edge_alpha: f64,
    /// A systematic error of each pair's translation not in its noise (m, 1-sigma per axis:
    /// for example a constant offset of the clasp centre), added to the pairwise covariances
    /// the loop checks use. 0 by default.
    pub edge_offset_sigma_m: f64,
    /// Joint-fit iteration limit.
    pub max_iterations: usize,
}

impl Default for CellOptions {
    fn default() -> Self {
        CellOptions {
            pairwise: CalibOptions::default(),
            loss: Loss::Huber(HUBER_DEFAULT),
            loop_alpha: 0.01,
            edge_alpha: 0.01,
            edge_offset_sigma_m: 0.0,
            max_iterations: 100,
        }
    }
}

/// How many times the other edges' residual scale an edge's must be to be flagged (besides its
/// F test), when no sensor sigma is stated. Pairs of robots with uncalibrated kinematic errors
/// leave residual scales that differ by up to about 2x from pair to pair (`three_robots.toml`
/// in the testbed: 0.076-0.160 mm rms), so the F test alone flags clean pairs; a 2 mm TCP
/// error with the tool turning between clasps leaves 5-150x (`tests/cells.rs`).
pub const EDGE_SCALE_RATIO: f64 = 3.0;

/// An error of a cell calibration: names the robot or the pair.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CellError {
    /// Fewer than two robots, or the reference is not one of them.
    #[error(
        "a cell needs at least two robots and a reference among them ({robots} robots, reference index {reference})"
    )]
    TooFewRobots {
        /// Robots given.
        robots: usize,
        /// The reference index given.
        reference: usize,
    },
    /// An edge names a robot index that does not exist, or the same robot twice.
    #[error("pair {edge}: {message}")]
    BadEdge {
        /// Edge index.
        edge: usize,
        /// What is wrong.
        message: String,
    },
    /// Some robots are joined to the reference by no chain of pairs.
    #[error(
        "the clasp graph is not connected: {} reached from `{reference}` by no chain of pairs; add a pair that \
         clasps with one of them",
        unreached.iter().map(|r| format!("`{r}`")).collect::<Vec<_>>().join(", ")
    )]
    Disconnected {
        /// The reference robot.
        reference: String,
        /// The robots not reached.
        unreached: Vec<String>,
    },
    /// One pair's own calibration failed (too few clasps, degenerate, implausible, ...).
    #[error("pair gripper `{gripper}` / probe `{probe}`: {source}")]
    Pair {
        /// The gripper robot.
        gripper: String,
        /// The probe robot.
        probe: String,
        /// Why.
        source: Box<CalibError>,
    },
    /// The joint fit's normal equations are singular (should not happen after the pairwise checks).
    #[error("the joint fit over all bases is singular: {0}")]
    Singular(String),
}

/// One robot's base in the joint solution.
#[derive(Debug, Clone)]
pub struct CellBase {
    /// `reference_from_base` (identity for the reference).
    pub reference_from_base: Isometry3<f64>,
    /// Its 6x6 covariance (`omega` rad, `dt` m, in the reference frame; zero for the reference).
    pub covariance: Matrix6<f64>,
}

/// The check of one loop of the cycle basis.
#[derive(Debug, Clone)]
pub struct LoopCheck {
    /// The robots around the loop, in order (the first is not repeated at the end).
    pub robots: Vec<usize>,
    /// The edges around the loop, in the same order.
    pub edges: Vec<usize>,
    /// The pairwise results composed around the loop (identity when they agree).
    pub misclosure: Isometry3<f64>,
    /// Its translation (mm) and rotation angle (deg).
    pub misclosure_mm: f64,
    /// Rotation angle of the misclosure (deg).
    pub misclosure_deg: f64,
    /// First-order covariance of `(log R, t)` of the misclosure (rad, m).
    pub covariance: Matrix6<f64>,
    /// `m^T C^-1 m`, 6 degrees of freedom.
    pub chi2: f64,
    /// Its p-value.
    pub p: f64,
    /// `p >= loop_alpha`.
    pub consistent: bool,
}

/// The check of one edge after the joint fit.
#[derive(Debug, Clone)]
pub struct EdgeCheck {
    /// Edge index.
    pub edge: usize,
    /// Clasps of the edge.
    pub clasps: usize,
    /// The edge's weighted residual sum over the scale it is judged by squared: the stated
    /// sigma's, or the other edges' pooled scale (then `chi2 / dof` is the F statistic).
    pub chi2: f64,
    /// Its share of the joint fit's redundancy.
    pub dof: f64,
    /// Its p-value.
    pub p: f64,
    /// `p < edge_alpha`.
    pub flagged: bool,
    /// RMS residual norm of its clasps after the joint fit (m).
    pub rms_residual_m: f64,
}

/// A calibrated cell.
#[derive(Debug, Clone)]
pub struct CellCalibration {
    /// Robot names.
    pub robots: Vec<String>,
    /// The reference robot.
    pub reference: usize,
    /// The joint solution, per robot.
    pub bases: Vec<CellBase>,
    /// Covariance of all bases but the reference's (6 per robot in robot order, reference
    /// left out): the cross-covariances are its off-diagonal blocks. With a prior it includes
    /// the prior's share, [`CellCalibration::model_covariance`].
    pub joint_covariance: DMatrix<f64>,
    /// The kinematic prior's share of `joint_covariance` (zero without a prior).
    pub model_covariance: DMatrix<f64>,
    /// Each edge's own calibration, in edge order.
    pub pairwise: Vec<Calibration>,
    /// The direct result per robot (its pair with the reference), where there is one.
    pub direct: Vec<Option<Isometry3<f64>>>,
    /// The chained result per robot (shortest path avoiding a direct edge), where there is one.
    pub chained: Vec<Option<Isometry3<f64>>>,
    /// The spanning tree's edges.
    pub tree: Vec<usize>,
    /// The loops of the cycle basis.
    pub loops: Vec<LoopCheck>,
    /// The edges.
    pub edges: Vec<EdgeCheck>,
    /// The joint fit's residual scale over all edges (per axis, m).
    pub pooled_scale_m: f64,
    /// Each edge's own residual scale, which weights it in the joint fit (per axis, m).
    pub edge_scales_m: Vec<f64>,
    /// The edge that most likely is wrong, when a check fails and leaving out that edge alone
    /// lets the rest agree.
    pub suspect_edge: Option<usize>,
    /// Every edge whose removal lets the rest agree (the suspect among them).
    pub suspect_candidates: Vec<usize>,
    /// Joint-fit iterations.
    pub iterations: usize,
}

impl CellCalibration {
    /// The cross-covariance of robots `i` and `j` (6x6; zero where either is the reference).
    pub fn cross_covariance(&self, i: usize, j: usize) -> Matrix6<f64> {
        match (self.slot(i), self.slot(j)) {
            (Some(a), Some(b)) => self.joint_covariance.fixed_view::<6, 6>(6 * a, 6 * b).into_owned(),
            _ => Matrix6::zeros(),
        }
    }

    fn slot(&self, robot: usize) -> Option<usize> {
        slot(self.reference, robot)
    }

    /// Whether every loop is consistent and no edge is flagged.
    pub fn consistent(&self) -> bool {
        self.loops.iter().all(|l| l.consistent) && self.edges.iter().all(|e| !e.flagged)
    }
}

/// Calibrates every base of a cell at once; see the module documentation.
pub fn calibrate_cell(problem: &CellProblem, options: &CellOptions) -> Result<CellCalibration, CellError> {
    let n = problem.robots.len();
    let reference = problem.reference;
    if n < 2 || reference >= n {
        return Err(CellError::TooFewRobots { robots: n, reference });
    }
    let edges = &problem.edges;
    for (i, e) in edges.iter().enumerate() {
        if e.gripper >= n || e.probe >= n {
            return Err(CellError::BadEdge { edge: i, message: format!("robot index beyond the {n} robots") });
        }
        if e.gripper == e.probe {
            return Err(CellError::BadEdge {
                edge: i,
                message: format!("robot `{}` cannot clasp with itself", problem.robots[e.gripper]),
            });
        }
    }
    let all = |_: usize| true;
    let parent = bfs(n, edges, reference, &all);
    let unreached: Vec<String> =
        (0..n).filter(|&r| r != reference && parent[r].is_none()).map(|r| problem.robots[r].clone()).collect();
    if !unreached.is_empty() {
        return Err(CellError::Disconnected { reference: problem.robots[reference].clone(), unreached });
    }
    let pairwise: Vec<Calibration> = edges
        .iter()
        .map(|e| {
            calibrate(&e.pairs, &options.pairwise).map_err(|source| CellError::Pair {
                gripper: problem.robots[e.gripper].clone(),
                probe: problem.robots[e.probe].clone(),
                source: Box::new(source),
            })
        })
        .collect::<Result<_, _>>()?;
    let estimates: Vec<Isometry3<f64>> = pairwise.iter().map(|c| c.base_a_from_base_b).collect();
    let mut covariances: Vec<Matrix6<f64>> = pairwise.iter().map(|c| c.uncertainty.covariance).collect();
    let s2 = options.edge_offset_sigma_m * options.edge_offset_sigma_m;
    for c in &mut covariances {
        for k in 3..6 {
            c[(k, k)] += s2;
        }
    }
    // Each edge's residual scale per axis: sqrt(2) times its point sigma.
    let scales: Vec<f64> =
        pairwise.iter().map(|c| (c.uncertainty.sigma_point_m * std::f64::consts::SQRT_2).max(1e-15)).collect();
    let stated = options.pairwise.sigma_point_m.map(|s| s * std::f64::consts::SQRT_2);

    // The kinematic prior: every parameter swung by +-1 sigma through each pairwise estimate
    // (a pair it does not touch keeps its estimate).
    let mut swings: Vec<Swing> = vec![];
    let mut moved_problems: Vec<(Vec<CellEdge>, Vec<CellEdge>)> = vec![];
    if let Some(prior) = &problem.prior {
        for j in (0..prior.sigma.len()).filter(|&j| prior.sigma[j] > 0.0) {
            let (plus, minus) = (prior.moved(problem, j, 1.0), prior.moved(problem, j, -1.0));
            let solve = |moved: &[CellEdge]| -> Result<Vec<Isometry3<f64>>, CellError> {
                (0..edges.len())
                    .map(|e| {
                        if !prior.touches(e, j) {
                            return Ok(estimates[e]);
                        }
                        estimate(&moved[e].pairs, &options.pairwise).map_err(|source| CellError::Pair {
                            gripper: problem.robots[edges[e].gripper].clone(),
                            probe: problem.robots[edges[e].probe].clone(),
                            source: Box::new(source),
                        })
                    })
                    .collect()
            };
            swings.push((solve(&plus)?, solve(&minus)?));
            moved_problems.push((plus, minus));
        }
    }
    let (tree_parent, cycles) = cycle_basis(n, edges, reference, &all);
    let tree: Vec<usize> = tree_parent.iter().flatten().copied().collect();
    let x0: Vec<Isometry3<f64>> = (0..n)
        .map(|r| compose(edges, &estimates, &tree_parent, reference, r).unwrap_or_else(Isometry3::identity))
        .collect();
    let mut joint = joint_fit(problem, &all, &scales, x0, options)?;
    // The prior's share of the joint covariance: each parameter's 1-sigma swing of the joint fit.
    let np = 6 * (n - 1);
    let mut model_covariance = DMatrix::zeros(np, np);
    for (plus, minus) in &moved_problems {
        let refit = |moved: &[CellEdge]| -> Result<Vec<Isometry3<f64>>, CellError> {
            let p = CellProblem { robots: problem.robots.clone(), reference, edges: moved.to_vec(), prior: None };
            Ok(joint_fit(&p, &all, &scales, joint.x.clone(), options)?.x)
        };
        let (xp, xm) = (refit(plus)?, refit(minus)?);
        let mut d = DVector::zeros(np);
        for k in 0..n {
            if let Some(i) = slot(reference, k) {
                let w = (xp[k].rotation * xm[k].rotation.inverse()).scaled_axis() / 2.0;
                let t = (xp[k].translation.vector - xm[k].translation.vector) / 2.0;
                for a in 0..3 {
                    d[6 * i + a] = w[a];
                    d[6 * i + 3 + a] = t[a];
                }
            }
        }
        model_covariance += &d * d.transpose();
    }
    if problem.prior.is_some() {
        joint.covariance += &model_covariance;
    }
    let pooled_m = overall_scale(&edge_sums(problem, &joint, &all));
    let edge_results = edge_checks(problem, &joint, &all, stated, options.edge_alpha);
    let loops: Vec<LoopCheck> = cycles
        .into_iter()
        .map(|(r, e)| check_loop(edges, r, e, &estimates, &covariances, &swings, options.loop_alpha))
        .collect();

    // Direct and chained.
    let direct: Vec<Option<Isometry3<f64>>> = (0..n)
        .map(|r| {
            if r == reference {
                return Some(Isometry3::identity());
            }
            let e = (0..edges.len())
                .filter(|&e| {
                    (edges[e].probe == reference && edges[e].gripper == r)
                        || (edges[e].gripper == reference && edges[e].probe == r)
                })
                .max_by_key(|&e| (edges[e].pairs.len(), std::cmp::Reverse(e)))?;
            Some(step(&edges[e], &estimates[e], reference))
        })
        .collect();
    let chained: Vec<Option<Isometry3<f64>>> = (0..n)
        .map(|r| {
            if r == reference {
                return Some(Isometry3::identity());
            }
            let direct_edge = |e: usize| {
                let (g, p) = (edges[e].gripper, edges[e].probe);
                (g == reference && p == r) || (p == reference && g == r)
            };
            let usable = |e: usize| !direct_edge(e);
            let parent = bfs(n, edges, reference, &usable);
            compose(edges, &estimates, &parent, reference, r)
        })
        .collect();

    // The suspect edge.
    let failing = loops.iter().any(|l| !l.consistent) || edge_results.iter().any(|e| e.flagged);
    let mut candidates = vec![];
    if failing {
        for cut in 0..edges.len() {
            let usable = |e: usize| e != cut;
            let parent = bfs(n, edges, reference, &usable);
            if (0..n).any(|r| r != reference && parent[r].is_none()) {
                // A bridge: its removal leaves a robot out, and nothing to check it against.
                continue;
            }
            let (_, cycles) = cycle_basis(n, edges, reference, &usable);
            let loops_ok = cycles.into_iter().all(|(r, e)| {
                check_loop(edges, r, e, &estimates, &covariances, &swings, options.loop_alpha).consistent
            });
            if !loops_ok {
                continue;
            }
            let refit = joint_fit(problem, &usable, &scales, joint.x.clone(), options)?;
            if edge_checks(problem, &refit, &usable, stated, options.edge_alpha).iter().all(|e| !e.flagged) {
                candidates.push(cut);
            }
        }
    }
    // Named only when one pair alone explains the failure: where several would (a single
    // loop with nothing in its residuals to tell its pairs apart), none is named.
    let suspect_edge = match candidates.as_slice() {
        [one] => Some(*one),
        _ => None,
    };

    let bases: Vec<CellBase> = (0..n)
        .map(|r| CellBase {
            reference_from_base: joint.x[r],
            covariance: match slot(reference, r) {
                Some(i) => joint.covariance.fixed_view::<6, 6>(6 * i, 6 * i).into_owned(),
                None => Matrix6::zeros(),
            },
        })
        .collect();
    Ok(CellCalibration {
        robots: problem.robots.clone(),
        reference,
        bases,
        joint_covariance: joint.covariance,
        model_covariance,
        pairwise,
        direct,
        chained,
        tree,
        loops,
        edges: edge_results,
        pooled_scale_m: pooled_m,
        edge_scales_m: scales,
        suspect_edge,
        suspect_candidates: candidates,
        iterations: joint.iterations,
    })
}
