//! The readings' makers: the encoder model (offset, gearbox wind-up, noise, quantisation) and
//! the gravity compensation the arms hold still with.

use std::path::Path;

use handclasp::kinematics::GravityModel;
use handclasp::scene::{Scene, load_scene};
use handclasp::sim::{Cell, Which};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scene(overrides: &[(&str, &str)]) -> Scene {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    load_scene(Path::new("scenes/default.toml"), &o).unwrap()
}

/// A cell after `seconds` at home.
fn settled(s: &Scene, seconds: f64) -> Cell {
    let mut cell = Cell::new(&handclasp::sim::SimSettings::of(s)).unwrap();
    let steps = (seconds / s.physics.dt_s).round() as usize;
    for _ in 0..steps {
        cell.step().unwrap();
    }
    cell
}

#[test]
fn encoders_read_joint_plus_offset_plus_wind_up_in_whole_counts() {
    let s = scene(&[]);
    let cell = settled(&s, 0.5);
    let count = std::f64::consts::TAU / s.sensors.encoder_counts_per_rev;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for which in [Which::A, Which::B] {
        let robot = cell.robot(which);
        let q = robot.q_phys(cell.physics());
        let g = robot.sim.world_from_base.rotation.inverse() * s.physics.gravity;
        let hold = robot.true_gravity_torques(&q, &g);
        // rigid gearboxes, no noise: the joint plus its zero offset, rounded to a count
        let rigid = handclasp::scene::Sensors {
            joint_stiffness_nm_per_rad: 0.0,
            encoder_noise_counts: 0.0,
            ..s.sensors.clone()
        };
        let r = cell.read_encoders(which, &rigid, &mut rng);
        for i in 0..q.len() {
            let want = q[i] + robot.zero_offsets[i];
            assert!((r[i] - want).abs() <= 0.5 * count * (1.0 + 1e-9), "{which:?} joint {i}: {} vs {want}", r[i]);
            assert!(((r[i] / count) - (r[i] / count).round()).abs() < 1e-6, "{which:?} joint {i}: not a whole count");
        }
        // the scene's gearboxes: plus the holding torque over the stiffness (a joint that
        // holds 50 N m winds up 2.5e-4 rad, 240 counts)
        let wound = handclasp::scene::Sensors { encoder_noise_counts: 0.0, ..s.sensors.clone() };
        let r = cell.read_encoders(which, &wound, &mut rng);
        for i in 0..q.len() {
            let want = q[i] + robot.zero_offsets[i] + hold[i] / s.sensors.joint_stiffness_nm_per_rad;
            assert!((r[i] - want).abs() <= 0.5 * count * (1.0 + 1e-9), "{which:?} joint {i}: {} vs {want}", r[i]);
        }
        assert!(hold.iter().any(|t| t.abs() > 10.0), "{which:?}: no joint holds a load at home: {hold:?}");
        // noise: 0.5 counts, then quantised: a spread of sqrt(0.5^2 + 1/12) = 0.577 counts;
        // over 3000 reads of 6 joints its estimate is good to about 1% (5% allowed)
        let (mut ss, mut n) = (0.0, 0usize);
        for _ in 0..3000 {
            let r = cell.read_encoders(which, &rigid_with_noise(&s), &mut rng);
            for i in 0..q.len() {
                let e = (r[i] - q[i] - robot.zero_offsets[i]) / count;
                ss += e * e;
                n += 1;
            }
        }
        let spread = (ss / n as f64).sqrt();
        assert!((spread / 0.577 - 1.0).abs() < 0.05, "{which:?}: noise spread {spread} counts");
    }
}

fn rigid_with_noise(s: &Scene) -> handclasp::scene::Sensors {
    handclasp::scene::Sensors { joint_stiffness_nm_per_rad: 0.0, ..s.sensors.clone() }
}

#[test]
fn holding_torques_are_the_gradient_of_the_potential_energy() {
    // the gravity model (the compensation and the wind-up) against central differences of
    // the robots' potential energy, from the URDF masses through forward kinematics alone
    let s = scene(&[]);
    for spec in [&s.a, &s.b] {
        let m = handclasp::kinematics::RobotModel::load(&spec.arm, Some(&spec.tool), &Default::default()).unwrap();
        let gm = GravityModel::new(&m);
        let g = Vector3::new(0.3, -0.5, -9.7);
        let potential = |q: &[f64]| -> f64 {
            let mut v = 0.0;
            for l in &m.robot.links {
                let mass = l.inertial.mass.value;
                let Ok(chain) = handclasp::kinematics::Chain::new(&m.robot, m.chain.base(), &l.name) else { continue };
                if mass <= 0.0 {
                    continue;
                }
                let sub: Vec<f64> = chain
                    .joints()
                    .iter()
                    .map(|j| m.chain.joints().iter().position(|a| a.name == j.name).map_or(0.0, |i| q[i]))
                    .collect();
                let com = chain.base_from_tip(&sub) * nalgebra::Point3::from(Vector3::from(l.inertial.origin.xyz.0));
                v -= mass * g.dot(&com.coords);
            }
            v
        };
        let q: Vec<f64> = spec.home.iter().enumerate().map(|(i, v)| v + 0.2 * (i as f64 - 2.5)).collect();
        let tau = gm.holding_torques(&q, &g);
        for i in 0..q.len() {
            let h = 1e-6;
            let (mut up, mut down) = (q.clone(), q.clone());
            up[i] += h;
            down[i] -= h;
            let grad = (potential(&up) - potential(&down)) / (2.0 * h);
            assert!((tau[i] - grad).abs() < 1e-5 * (1.0 + grad.abs()), "joint {i}: {} vs dV/dq {grad}", tau[i]);
        }
    }
}

#[test]
fn gravity_compensation_removes_exactly_the_gravity_sag() {
    // at home for 1 s, with and without the feed-forward: the joints differ by the holding
    // torque over the servo stiffness (2% allowed: the servo's damping and the solver). What
    // remains with it on is the joint servo's own solver deficit, the same with gravity off
    // (A's shoulder about 1.9e-4 rad), which moves the arm but not the readings' truth.
    let always = settled(&scene(&[("controller.gravity_compensation", "\"always\"")]), 1.0);
    let never = settled(&scene(&[("controller.gravity_compensation", "\"never\"")]), 1.0);
    let s = scene(&[]);
    let mut checked = 0;
    for which in [Which::A, Which::B] {
        let (ra, rn) = (always.robot(which), never.robot(which));
        let (qa, qn) = (ra.q_phys(always.physics()), rn.q_phys(never.physics()));
        let g = rn.sim.world_from_base.rotation.inverse() * s.physics.gravity;
        let hold = rn.true_gravity_torques(&qn, &g);
        for i in 0..qa.len() {
            let sag = qn[i] - qa[i];
            let predicted = -hold[i] / s.controller.arm_stiffness_nm_per_rad;
            if predicted.abs() > 1e-5 {
                assert!(
                    (sag / predicted - 1.0).abs() < 0.02,
                    "{which:?} joint {i}: sag {sag:e}, predicted {predicted:e}"
                );
                checked += 1;
            } else {
                assert!((sag - predicted).abs() < 3e-6, "{which:?} joint {i}: sag {sag:e}, predicted {predicted:e}");
            }
        }
    }
    assert_eq!(checked, 4, "the shoulders and elbows of both arms carry gravity at home");
}
