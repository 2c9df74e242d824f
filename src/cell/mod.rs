//! A cell's readings to its calibration problem, and a cell's clasps without physics.
//!
//! [`problem`] turns every reading into a clasp point pair of its pair's two robots (each
//! robot's nominal forward kinematics to the TCP of its role) and builds the clasp graph
//! [`calibrate_cell`](crate::calib::calibrate_cell) solves. [`synthetic`] makes a cell's
//! readings from its truth keys by inverse kinematics on the true chains (no physics: the
//! testbed does not run cells yet): a wrongly taught probe TCP (`probe_tcp_error_mm`), a
//! clasp's misalignment and the encoders' noise are modelled; contact mechanics are not.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::calib::cell::{CellPrior, ClaspDerivatives};
use crate::calib::{CellEdge, CellProblem, ClaspPair, KinematicPrior};
use crate::data::CellReading;
use crate::kinematics::{Chain, JointCorrections, JointKind, reach};
use crate::scene::cell::{Cell, CellRobotTruth};

/// Why a cell's readings or synthetic clasps could not be made.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CellInputError {
    /// A reading does not fit its robot's chain (count, limits).
    #[error("clasp `{clasp}` (line {line}), robot `{robot}`: {message}")]
    Reading {
        /// Clasp id.
        clasp: String,
        /// Line of the readings file.
        line: usize,
        /// The robot.
        robot: String,
        /// What is wrong.
        message: String,
    },
    /// Synthetic clasps need truth keys or a box the cell does not state.
    #[error("{0}")]
    Missing(String),
    /// A synthetic clasp point that a robot's true chain cannot reach.
    #[error("pair {pair}: clasp point {point_mm:?} mm (in `{probe}`'s base) is out of `{robot}`'s reach from its home")]
    Unreachable {
        /// The pair (`gripper/probe`).
        pair: String,
        /// The probe robot.
        probe: String,
        /// The robot that cannot reach it.
        robot: String,
        /// The point (mm, probe robot's base).
        point_mm: [f64; 3],
    },
}

/// Robot names and joint names, as the readings' columns name them.
pub fn columns(cell: &Cell) -> Vec<(String, Vec<String>)> {
    cell.robots.iter().map(|r| (r.name.clone(), r.joints.clone())).collect()
}

/// Each pair's (gripper, probe) robot indices.
pub fn pair_indices(cell: &Cell) -> Vec<(usize, usize)> {
    cell.pairs.iter().map(|p| (p.gripper, p.probe)).collect()
}

/// Each robot's first parameter index: robot r's joint zero offsets at `first[r] + i`, its
/// link lengths at `first[r] + dof + i`.
fn parameter_index(cell: &Cell) -> Vec<usize> {
    let mut first = vec![];
    let mut k = 0;
    for r in &cell.robots {
        first.push(k);
        k += 2 * r.joints.len();
    }
    first
}

/// The prior's 1-sigma per parameter: zero offsets of revolute joints, every joint origin's
/// length (a prismatic joint's zero offset, in metres, is left at 0: the prior is in radians).
fn prior_sigma(cell: &Cell, prior: &KinematicPrior) -> Vec<f64> {
    let mut sigma = vec![];
    for r in &cell.robots {
        let prismatic: Vec<bool> = match r.probe.as_ref().or(r.gripper.as_ref()) {
            Some(m) => m.chain.joints().iter().map(|j| j.kind == JointKind::Prismatic).collect(),
            None => vec![false; r.joints.len()],
        };
        sigma.extend(prismatic.iter().map(|&p| if p { 0.0 } else { prior.zero_offset_sigma_rad }));
        sigma.extend(std::iter::repeat_n(prior.link_length_sigma_m, r.joints.len()));
    }
    sigma
}

/// The cell's calibration problem from its readings; with a kinematic prior, the clasp points'
/// derivatives with respect to every robot's zero offsets and link lengths come with it.
pub fn problem(
    cell: &Cell,
    readings: &[CellReading],
    prior: Option<&KinematicPrior>,
) -> Result<CellProblem, CellInputError> {
    let (mut p, derivatives) = problem_through(cell, readings, &vec![0.0; parameter_count(cell)], prior.is_some())?;
    p.prior = prior.map(|k| CellPrior { sigma: prior_sigma(cell, k), derivatives });
    Ok(p)
}

/// How many kinematic parameters the cell's robots have (two per joint).
pub fn parameter_count(cell: &Cell) -> usize {
    cell.robots.iter().map(|r| 2 * r.joints.len()).sum()
}

/// The robot's chain for its role, corrected by `theta` (the global parameter vector).
fn corrected_chain(
    cell: &Cell,
    r: usize,
    model: &crate::kinematics::RobotModel,
    theta: &[f64],
) -> crate::kinematics::Chain {
    let first = parameter_index(cell)[r];
    let n = model.chain.dof();
    if theta[first..first + 2 * n].iter().all(|v| *v == 0.0) {
        return model.chain.clone();
    }
    model.chain.corrected(&JointCorrections {
        zero_offsets: theta[first..first + n].to_vec(),
        link_lengths_m: theta[first + n..first + 2 * n].to_vec(),
        compliance_rad_per_nm: vec![0.0; n],
    })
}

/// The problem's points through chains corrected by `theta`, and with `derivatives` their
/// derivatives with respect to every parameter there.
fn problem_through(
    cell: &Cell,
    readings: &[CellReading],
    theta: &[f64],
    with_derivatives: bool,
) -> Result<(CellProblem, Vec<Vec<ClaspDerivatives>>), CellInputError> {
    let first = parameter_index(cell);
    let chains: Vec<(Option<crate::kinematics::Chain>, Option<crate::kinematics::Chain>)> = cell
        .robots
        .iter()
        .enumerate()
        .map(|(r, robot)| {
            (
                robot.probe.as_ref().map(|m| corrected_chain(cell, r, m, theta)),
                robot.gripper.as_ref().map(|m| corrected_chain(cell, r, m, theta)),
            )
        })
        .collect();
    let mut derivatives: Vec<Vec<ClaspDerivatives>> = vec![vec![]; cell.pairs.len()];
    let mut edges: Vec<CellEdge> =
        cell.pairs.iter().map(|p| CellEdge { gripper: p.gripper, probe: p.probe, pairs: vec![] }).collect();
    for c in readings {
        let pair = &cell.pairs[c.pair];
        let (g, p) = (&cell.robots[pair.gripper], &cell.robots[pair.probe]);
        let tcp = |chain: Option<&crate::kinematics::Chain>, q: &[f64], robot: &str| {
            let m =
                chain.ok_or_else(|| CellInputError::Missing(format!("robot `{robot}` has no model for its role")))?;
            m.check_q(q).map_err(|e| CellInputError::Reading {
                clasp: c.id.clone(),
                line: c.line,
                robot: robot.to_string(),
                message: e.to_string(),
            })?;
            Ok::<_, CellInputError>(Point3::from(m.base_from_tip(q).translation.vector))
        };
        let (probe_chain, gripper_chain) = (chains[pair.probe].0.as_ref(), chains[pair.gripper].1.as_ref());
        let p_in_probe = tcp(probe_chain, &c.q_probe, &p.name)?;
        let p_in_gripper = tcp(gripper_chain, &c.q_gripper, &g.name)?;
        edges[c.pair].pairs.push(ClaspPair::new(c.id.clone(), p_in_probe, p_in_gripper));
        if with_derivatives {
            let of = |chain: Option<&crate::kinematics::Chain>, q: &[f64], r: usize| -> Vec<(usize, Vector3<f64>)> {
                let Some(m) = chain else { return vec![] };
                let (_, d_offset, d_length) = m.tip_parameter_derivatives(q);
                let n = d_offset.len();
                let offsets = d_offset.into_iter().enumerate().map(|(i, d)| (first[r] + i, d));
                offsets.chain(d_length.into_iter().enumerate().map(|(i, d)| (first[r] + n + i, d))).collect()
            };
            derivatives[c.pair].push(ClaspDerivatives {
                probe: of(probe_chain, &c.q_probe, pair.probe),
                gripper: of(gripper_chain, &c.q_gripper, pair.gripper),
            });
        }
    }
    let problem = CellProblem {
        robots: cell.robots.iter().map(|r| r.name.clone()).collect(),
        reference: cell.reference,
        edges,
        prior: None,
    };
    Ok((problem, derivatives))
}

/// A cell's kinematic identification across its pairs.
#[derive(Debug, Clone)]
pub struct CellIdentification {
    /// Every robot's `reference_from_base` through the corrected chains.
    pub bases: Vec<Isometry3<f64>>,
    /// Every parameter's value (global index: robot r's zero offsets at its first index, then
    /// its link lengths; zero where held or not chosen).
    pub theta: Vec<f64>,
    /// The estimated parameters: (robot, kind, joint, value, 1-sigma), in rad and m.
    pub estimated: Vec<CellParam>,
    /// The chosen parameters held at zero: (robot, kind, joint).
    pub held: Vec<CellParam>,
    /// The residual scale after the fit (m, per axis).
    pub scale_m: f64,
    /// RMS residual norm per pair after the fit (m).
    pub pair_rms_m: Vec<f64>,
    /// Each pair's residuals against the others' after the fit.
    pub pair_checks: Vec<crate::calib::IdentifiedEdge>,
    /// The pair whose residuals alone stand out (exactly one flagged), if any.
    pub suspect_pair: Option<usize>,
    /// Covariance of the bases (6 per robot but the reference).
    pub base_covariance: nalgebra::DMatrix<f64>,
    /// Re-linearisations.
    pub passes: usize,
}

/// One kinematic parameter of a cell's robot.
#[derive(Debug, Clone, PartialEq)]
pub struct CellParam {
    /// Robot index.
    pub robot: usize,
    /// `"joint-offset"` or `"link-length"`.
    pub kind: crate::calib::ParamKind,
    /// The joint's name.
    pub joint: String,
    /// Its value (rad, or m), 0 when held.
    pub value: f64,
    /// Its 1-sigma (0 when held).
    pub sigma: f64,
}

impl CellIdentification {
    /// The corrected chain of robot `r` in the role `model` is the chain of.
    pub fn chain(&self, cell: &Cell, r: usize, model: &crate::kinematics::RobotModel) -> crate::kinematics::Chain {
        corrected_chain(cell, r, model, &self.theta)
    }
}

/// Identifies every robot's chosen parameters (`set`: joint offsets and/or link lengths) and
/// every base at once from all pairs' readings, starting from the bases `x0` (the joint
/// fit's): linearised steps ([`crate::calib::identify_step`]), each through the chains the
/// previous one corrected, until the parameters move by less than 1e-12.
pub fn identify_cell(
    cell: &Cell,
    readings: &[CellReading],
    set: crate::calib::ParamSet,
    x0: &[Isometry3<f64>],
) -> Result<CellIdentification, crate::calib::CellError> {
    let bad = |e: CellInputError| crate::calib::CellError::Singular(e.to_string());
    let first = parameter_index(cell);
    let mut candidates = vec![];
    for (r, robot) in cell.robots.iter().enumerate() {
        let n = robot.joints.len();
        if set.zero_offsets {
            candidates.extend((0..n).map(|i| first[r] + i));
        }
        if set.link_lengths {
            candidates.extend((0..n).map(|i| first[r] + n + i));
        }
    }
    let mut theta = vec![0.0; parameter_count(cell)];
    let mut x = x0.to_vec();
    let mut last = None;
    let mut held_first: Vec<usize> = vec![];
    let mut passes = 0;
    let mut chosen: Option<Vec<usize>> = None;
    for _ in 0..6 {
        passes += 1;
        let (problem, derivatives) = problem_through(cell, readings, &theta, true).map_err(bad)?;
        // the parameters are chosen once, at the first linearisation; later passes keep them
        let cands = chosen.clone().unwrap_or_else(|| candidates.clone());
        let s = crate::calib::identify_step(
            &problem,
            &derivatives,
            &cands,
            &x,
            crate::calib::Loss::Huber(crate::calib::HUBER_DEFAULT),
            20,
            crate::calib::CellOptions::default().edge_alpha,
        )?;
        if chosen.is_none() {
            chosen = Some(s.estimated.iter().map(|(j, _)| *j).collect());
            held_first = s.held.clone();
        }
        let moved = s.estimated.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
        for (j, v) in &s.estimated {
            theta[*j] += v;
        }
        x = s.bases.clone();
        last = Some(s);
        if moved < 1e-12 {
            break;
        }
    }
    let Some(s) = last else { unreachable!("at least one pass") };
    let describe = |j: usize, value: f64, sigma: f64| -> CellParam {
        let r = (0..cell.robots.len()).rev().find(|&r| first[r] <= j).unwrap_or(0);
        let n = cell.robots[r].joints.len();
        let (kind, i) = if j - first[r] < n {
            (crate::calib::ParamKind::ZeroOffset, j - first[r])
        } else {
            (crate::calib::ParamKind::LinkLength, j - first[r] - n)
        };
        CellParam { robot: r, kind, joint: cell.robots[r].joints[i].clone(), value, sigma }
    };
    let estimated = s
        .estimated
        .iter()
        .enumerate()
        .map(|(i, (j, _))| describe(*j, theta[*j], s.covariance[(i, i)].max(0.0).sqrt()))
        .collect();
    let held = held_first.into_iter().map(|j| describe(j, 0.0, 0.0)).collect();
    Ok(CellIdentification {
        bases: s.bases,
        theta,
        estimated,
        held,
        scale_m: s.scale_m,
        pair_rms_m: s.edge_rms_m,
        suspect_pair: {
            let flagged: Vec<usize> = (0..s.edges.len()).filter(|&k| s.edges[k].flagged).collect();
            (flagged.len() == 1).then(|| flagged[0])
        },
        pair_checks: s.edges,
        base_covariance: s.base_covariance,
        passes,
    })
}

/// What the synthetic clasps add to the true geometry.
#[derive(Debug, Clone, Copy)]
pub struct SyntheticNoise {
    /// Misalignment of a clasp: the gripper's TCP off the probe's, isotropic (m, 1-sigma per axis).
    pub misalignment_m: f64,
    /// Encoder noise (rad, 1-sigma per joint).
    pub encoder_rad: f64,
    /// Whether the robots carry their stated kinematic errors.
    pub kinematic_errors: bool,
}

impl Default for SyntheticNoise {
    /// 10 um of misalignment (the default cell's clasp scatter is 3-11 um per axis) and half a
    /// count of a 2^20-count encoder.
    fn default() -> Self {
        SyntheticNoise {
            misalignment_m: 10e-6,
            encoder_rad: 0.5 / 1_048_576.0 * std::f64::consts::TAU,
            kinematic_errors: true,
        }
    }
}

/// The true `reference_from_base` of every robot (from the truth keys).
pub fn true_bases(cell: &Cell) -> Result<Vec<Isometry3<f64>>, CellInputError> {
    let world: Vec<Isometry3<f64>> = truths(cell)?.iter().map(|t| t.world_from_base).collect();
    let reference = world[cell.reference];
    Ok(world.iter().map(|w| reference.inverse() * w).collect())
}

/// Every robot's truth, in robot order; an error names the first robot without one.
fn truths(cell: &Cell) -> Result<Vec<&CellRobotTruth>, CellInputError> {
    cell.robots
        .iter()
        .map(|r| {
            r.truth.as_ref().ok_or_else(|| {
                CellInputError::Missing(format!(
                    "robot `{}` has no truth (world_from_base and home_rad) for synthetic clasps",
                    r.name
                ))
            })
        })
        .collect()
}

/// A cell's readings without physics: for every pair, `count` points uniform in its box (the
/// probe robot's base), the probe robot's true TCP (with its TCP error) put there and the
/// gripper's true TCP put there plus the misalignment, both by position-only IK from home on
/// the true chains, then the encoders' noise. Same cell and seed, same readings.
pub fn synthetic(cell: &Cell, seed: u64, noise: &SyntheticNoise) -> Result<Vec<CellReading>, CellInputError> {
    let bases = true_bases(cell)?;
    let truths = truths(cell)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xCE11_0025);
    let gauss = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
    let true_chain = |r: usize, model: &crate::kinematics::RobotModel| -> Chain {
        let t = truths[r];
        let n = model.chain.dof();
        let c = if noise.kinematic_errors {
            JointCorrections {
                zero_offsets: t.zero_offsets_rad.clone(),
                link_lengths_m: t.link_length_errors_m.clone(),
                compliance_rad_per_nm: vec![0.0; n],
            }
        } else {
            JointCorrections::zero(n)
        };
        model.chain.corrected(&c)
    };
    let mut out = vec![];
    for (k, pair) in cell.pairs.iter().enumerate() {
        let name = cell.pair_name(k);
        let (Some(count), Some((lo, hi))) = (pair.count, pair.clasp_box) else {
            return Err(CellInputError::Missing(format!(
                "pair {name}: synthetic clasps need its `count`, `box_min_m` and `box_max_m`"
            )));
        };
        let (g, p) = (&cell.robots[pair.gripper], &cell.robots[pair.probe]);
        let (Some(gm), Some(pm)) = (g.gripper.as_ref(), p.probe.as_ref()) else {
            return Err(CellInputError::Missing(format!("pair {name}: a robot has no model for its role")));
        };
        let (tg, tp) = (true_chain(pair.gripper, gm), true_chain(pair.probe, pm));
        let (hg, hp) = (&truths[pair.gripper].home, &truths[pair.probe].home);
        let gripper_from_probe = bases[pair.gripper].inverse() * bases[pair.probe];
        for c in 0..count {
            let point = Point3::from(Vector3::from_fn(|i, _| rng.random_range(lo[i]..hi[i])));
            let unreachable = |robot: &str| CellInputError::Unreachable {
                pair: name.clone(),
                probe: p.name.clone(),
                robot: robot.to_string(),
                point_mm: [point.x * 1e3, point.y * 1e3, point.z * 1e3],
            };
            // The probe's true TCP is its nominal one moved by the error in the TCP frame.
            let e = p.probe_tcp_error_m;
            let mut qp = reach(&tp, &point, hp).ok_or_else(|| unreachable(&p.name))?;
            for _ in 0..5 {
                let r = tp.base_from_tip(&qp).rotation;
                qp = reach(&tp, &(point - r * e), &qp).ok_or_else(|| unreachable(&p.name))?;
            }
            let mis = Vector3::from_fn(|_, _| gauss(&mut rng)) * noise.misalignment_m;
            let in_gripper = gripper_from_probe.transform_point(&point) + mis;
            let qg = reach(&tg, &in_gripper, hg).ok_or_else(|| unreachable(&g.name))?;
            let noisy = |q: Vec<f64>, rng: &mut ChaCha8Rng| -> Vec<f64> {
                q.into_iter().map(|v| v + gauss(rng) * noise.encoder_rad).collect()
            };
            let (q_gripper, q_probe) = (noisy(qg, &mut rng), noisy(qp, &mut rng));
            out.push(CellReading { id: format!("{}-{}-{c:02}", g.name, p.name), line: 0, pair: k, q_gripper, q_probe });
        }
    }
    Ok(out)
}
