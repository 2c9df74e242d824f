//! The block rows: a block's slip onset and hold drift on a plate, pressed by a multibody
//! finger, and one V-groove finger's wedge onset ([`crate::sim::rig`]).

use nalgebra::Vector3;

use super::ValidateSettings;
use super::protocol::{SLIP_ONSET_M, Watch};
use super::{Experiment, ExperimentId, ToleranceKind, Unit};
use crate::sim::SimError;
use crate::sim::rig::{BlockRig, WedgeRig};

/// The push protocol: settle 0.5 s, hold at 0.8 `capacity` for 5 s (the drift over its last
/// 4 s, um/s), then ramp to 1.5 `capacity` over 15 s; the onset is the push when the block has
/// moved 50 um from where the ramp began. `each_step` applies any other load before a step.
pub(super) fn push_protocol(
    rig: &mut BlockRig,
    capacity: f64,
    dt: f64,
    row: &str,
    mut each_step: impl FnMut(&mut BlockRig),
) -> Result<(f64, f64), SimError> {
    let push_dir = rig.push_dir();
    let position = |w: &BlockRig| w.position();
    let mut watch = Watch::new(row, dt);
    let mut push = |w: &mut BlockRig, f: f64| {
        w.push(f);
        each_step(w);
        let diverged = w.step(Watch::MAX_SPEED_M_S);
        watch.check(diverged)
    };
    let world = rig;
    for _ in 0..(0.5 / dt) as usize {
        push(world, 0.0)?;
    }
    let hold_steps = (5.0 / dt) as usize;
    let mut at_1s = Vector3::zeros();
    for k in 0..hold_steps {
        push(world, 0.8 * capacity)?;
        if k == (1.0 / dt) as usize {
            at_1s = position(world);
        }
    }
    let drift_um_s = (position(world) - at_1s).dot(&push_dir).abs() / 4.0 * 1e6;
    let start = position(world);
    let ramp_steps = (15.0 / dt) as usize;
    for k in 0..ramp_steps {
        let f = capacity * (0.8 + 0.7 * k as f64 / ramp_steps as f64);
        push(world, f)?;
        if (position(world) - start).dot(&push_dir) > 50e-6 {
            return Ok((f, drift_um_s));
        }
    }
    Ok((f64::NAN, drift_um_s))
}

/// `block-slip-onset` and `block-hold-drift`: the block on the plate, friction `mu` = finger
/// friction x probe friction (the clasp's), pushed horizontally at its centre of mass.
/// Coulomb: it stays while the push is below `mu m g` and slides above; onset within 10%,
/// hold drift below 1 um/s.
pub(super) fn block_experiments(s: &ValidateSettings) -> Result<Vec<Experiment>, SimError> {
    let mu = s.sim.physics.clasp_mu();
    let g = s.sim.physics.gravity.norm();
    let mut rig = BlockRig::new(&s.sim.physics, mu);
    let capacity = mu * 1.0 * g;
    let (onset, drift_um_s) = push_protocol(&mut rig, capacity, s.sim.physics.dt_s, "block-slip-onset", |_| {})?;
    Ok(vec![
        Experiment::new(
            ExperimentId::BlockSlipOnset,
            None,
            onset,
            capacity,
            Unit::Newton,
            0.10,
            ToleranceKind::Relative,
        ),
        Experiment::new(
            ExperimentId::BlockHoldDrift,
            None,
            drift_um_s,
            0.0,
            Unit::MicronPerSecond,
            1.0,
            ToleranceKind::Absolute,
        ),
    ])
}

/// `finger-slip-onset`: the same block pressed onto the plate by a multibody finger (another
/// solver path: a fixed root and a 0.05 kg finger on a prismatic joint along gravity), pushed
/// down with the scene's grip force `N`, applied as a force pair between the finger and its
/// root (as the gripper's drive). Friction `mu` at both faces, and the finger cannot follow
/// the block sideways, so Coulomb's onset is `mu (m g + N) + mu N`; 10%.
pub(super) fn finger_slip_onset(s: &ValidateSettings) -> Result<Experiment, SimError> {
    let mu = s.sim.physics.clasp_mu();
    let g = s.sim.physics.gravity.norm();
    let press = s.sim.controller.grip_force_n;
    let mut rig = BlockRig::new(&s.sim.physics, mu);
    let finger = rig.add_pressing_finger(press);
    let capacity = mu * (1.0 * g + press) + mu * press;
    let (onset, _) = push_protocol(&mut rig, capacity, s.sim.physics.dt_s, "finger-slip-onset", |w| w.press(&finger))?;
    Ok(Experiment::new(
        ExperimentId::FingerSlipOnset,
        None,
        onset,
        capacity,
        Unit::Newton,
        0.10,
        ToleranceKind::Relative,
    ))
}

/// `finger-wedge-onset`: one of the clasp's V-groove fingers (finger 1's two walls at 45
/// degrees, as in `robots/gripper.urdf`) on a prismatic joint, pushed onto a fixed 30 mm
/// ball with the scene's grip force `F` as a force pair with its carriage; the carriage, on
/// a prismatic joint across the groove (a multibody chain: fixed root, 1 kg carriage, 0.05 kg
/// finger), is pushed with a ramp to 1.5 times the wedge's capacity over 12 s. The ball can
/// only leave by sliding up one wall while the finger opens against `F`: Coulomb's wedge
/// holds until `F (1 + mu) / (1 - mu)`; the onset (the push when the finger has opened by
/// 50 um) against it; 10%. The clasp's pull-out across a groove adds the other
/// finger's friction to this.
pub(super) fn finger_wedge_onset(s: &ValidateSettings) -> Result<Experiment, SimError> {
    let mu = s.sim.physics.clasp_mu();
    let grip = s.sim.controller.grip_force_n;
    let capacity = if mu < 1.0 { grip * (1.0 + mu) / (1.0 - mu) } else { f64::INFINITY };
    let mut w = WedgeRig::new(&s.sim.physics);
    let dt = s.sim.physics.dt_s;
    let settle = (1.0 / dt) as usize;
    let ramp = (12.0 / dt) as usize;
    let mut y0 = 0.0;
    let mut onset = f64::NAN;
    let mut watch = Watch::new("finger-wedge-onset", dt);
    for k in 0..settle + ramp {
        let load = if k < settle { 0.0 } else { 1.5 * capacity * (k - settle) as f64 / ramp as f64 };
        w.load(grip, load);
        let diverged = w.step(Watch::MAX_SPEED_M_S);
        watch.check(diverged)?;
        let y = w.finger_opening_m();
        if k == settle {
            y0 = y;
        }
        // the ball rides up a wall: the finger opens
        if k > settle && y - y0 > SLIP_ONSET_M {
            onset = load;
            break;
        }
    }
    Ok(Experiment::new(
        ExperimentId::FingerWedgeOnset,
        None,
        onset,
        capacity,
        Unit::Newton,
        0.10,
        ToleranceKind::Relative,
    ))
}
