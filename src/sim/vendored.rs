//! Checks of the vendored rapier3d's patches (`vendor/rapier3d/PATCH.md`): the crate's own
//! test targets are not vendored, so they live here.

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector, LU};
    use rapier3d::dynamics::DenseLu;
    use rapier3d::math::Real;

    fn lcg(state: &mut u64) -> Real {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) as Real
    }

    fn bits(v: &DMatrix<Real>) -> Vec<u32> {
        v.as_slice().iter().map(|x| x.to_bits()).collect()
    }

    /// The multibody's reused-storage LU is nalgebra's `LU` bit for bit: factors and solutions
    /// of random matrices of sizes 1 to 12, symmetric positive definite ones (what the mass
    /// matrices are), matrices with a zero column (a zero pivot, skipped by both) and a
    /// factorisation reused at a new size.
    #[test]
    fn dense_lu_is_nalgebra_lu_bit_for_bit() {
        let mut s = 7u64;
        let mut ours = DenseLu::new();
        let mut singular = 0;
        for trial in 0..600 {
            let n = 1 + trial % 12;
            let mut a = DMatrix::from_fn(n, n, |_, _| lcg(&mut s));
            if trial % 3 == 1 {
                a = &a * a.transpose() + DMatrix::identity(n, n) * 0.01;
            }
            if trial % 7 == 3 && n > 2 {
                a.column_mut(1).fill(0.0);
            }
            let b = DMatrix::from_fn(n, 1 + trial % 3, |_, _| lcg(&mut s));
            let theirs = LU::new(a.clone());
            ours.factor(a.as_view());
            assert_eq!(ours.dim(), n);
            assert_eq!(bits(ours.packed()), bits(theirs.lu_internal()), "factors, trial {trial}");
            let (mut x_ours, mut x_theirs) = (b.clone(), b.clone());
            let ok = theirs.solve_mut(&mut x_theirs);
            assert_eq!(ours.solve_mut(&mut x_ours), ok, "trial {trial}");
            // as the multibody solves: one column, a view into a longer vector
            let mut padded = DVector::from_fn(n + 5, |_, _| lcg(&mut s));
            padded.rows_mut(2, n).copy_from(&b.column(0));
            assert_eq!(ours.solve_mut(&mut padded.rows_mut(2, n)), ok, "view, trial {trial}");
            if ok {
                assert_eq!(bits(&x_ours), bits(&x_theirs), "solution, trial {trial}");
                let col = DMatrix::from_column_slice(n, 1, padded.rows(2, n).into_owned().as_slice());
                assert_eq!(bits(&col), bits(&x_theirs.columns(0, 1).into_owned()), "view, trial {trial}");
                let residual = (&a * &x_ours - &b).amax();
                assert!(residual < 1e-2, "trial {trial}: residual {residual}");
            } else {
                singular += 1;
            }
        }
        // the zero-column cases are singular: both report it
        assert!(singular > 10, "{singular} singular trials");
        let v = DVector::from_element(3, 1.0);
        ours.factor(DMatrix::<Real>::identity(3, 3).as_view());
        assert_eq!(ours.solve(&DMatrix::from_column_slice(3, 1, v.as_slice())).unwrap()[(2, 0)], 1.0);
    }

    /// Patch 4 (inactive limit rows): a multibody joint inside its limits moves as if it had
    /// none, and one pushed past a limit is stopped there, from either side. A 1 kg carriage
    /// on a prismatic joint limited to +-50 mm, pushed with 10 N, no gravity, 1/240 s steps:
    /// in 0.05 s it travels 10 / 2 * 0.05^2 = 12.5 mm (free), after 1 s it would be 5 m away.
    #[test]
    fn a_multibody_limit_holds_only_beyond_it() {
        use rapier3d::prelude::*;
        for sign in [1.0f32, -1.0] {
            let mut w = PhysicsWorld { gravity: Vec3::ZERO, ..Default::default() };
            w.integration_parameters.dt = 1.0 / 240.0;
            let root = w.insert_body(RigidBodyBuilder::fixed());
            let carriage = w.insert_body(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(MassProperties::new(Vec3::ZERO, 1.0, Vec3::splat(1e-3)))
                    .can_sleep(false),
            );
            w.multibody_joints.insert(root, carriage, PrismaticJointBuilder::new(Vec3::X).limits([-0.05, 0.05]), true);
            let x = |w: &PhysicsWorld| w.bodies.get(carriage).map_or(f32::NAN, |b| b.translation().x);
            for step in 1..=240 {
                if let Some(b) = w.bodies.get_mut(carriage) {
                    b.reset_forces(true);
                    b.add_force(Vec3::new(10.0 * sign, 0.0, 0.0), true);
                }
                w.step();
                if step == 12 {
                    // inside the limits: the free motion, to the step's integration (one step's
                    // velocity, 0.17 mm, either way)
                    let free = 0.0125 * sign;
                    assert!((x(&w) - free).abs() < 4e-4, "sign {sign}: {} m after 0.05 s, free {free}", x(&w));
                }
            }
            // held at the limit (a soft limit: its spring gives a little under 10 N)
            assert!((x(&w) - 0.05 * sign).abs() < 2e-3, "sign {sign}: {} m after 1 s", x(&w));
        }
    }

    /// Patch 6 (mass matrix per step): a double pendulum of two 1 kg, 0.5 m links on revolute
    /// joints, released from horizontal under gravity, swung for 1 s at 1/240 s steps of 4
    /// substeps with its mass matrix formed once per step and formed before every substep
    /// (Rapier's). Both are compared with a reference at 1/2400 s steps (the mass matrix
    /// changes little within so short a step either way). The switch is live (the two differ)
    /// and the per-step update is about as accurate as Rapier's: each link ends within 1.5
    /// times Rapier's distance from the reference. (Measured: 0.53 mm per step, 0.69 mm per
    /// substep, 0.18 mm between them, after a swing of 1.4 m.)
    #[test]
    fn a_mass_matrix_kept_over_a_step_swings_a_pendulum_as_rapier_does() {
        use rapier3d::prelude::*;
        let swing = |per_step: bool, steps_per_s: usize| -> (Vec3, Vec3) {
            let mut w = PhysicsWorld { gravity: Vec3::new(0.0, 0.0, -9.81), ..Default::default() };
            w.integration_parameters.dt = 1.0 / steps_per_s as f32;
            w.integration_parameters.num_solver_iterations = 4;
            w.integration_parameters.multibody_mass_matrix_per_step = per_step;
            let link = |w: &mut PhysicsWorld, x: f32| {
                w.insert_body(
                    RigidBodyBuilder::dynamic()
                        .translation(Vec3::new(x, 0.0, 0.0))
                        .additional_mass_properties(MassProperties::new(Vec3::ZERO, 1.0, Vec3::splat(0.02)))
                        .can_sleep(false),
                )
            };
            let root = w.insert_body(RigidBodyBuilder::fixed());
            let (a, b) = (link(&mut w, 0.25), link(&mut w, 0.75));
            let hinge = |anchor: f32| {
                RevoluteJointBuilder::new(Vec3::Y)
                    .local_anchor1(Vec3::new(anchor, 0.0, 0.0))
                    .local_anchor2(Vec3::new(-0.25, 0.0, 0.0))
            };
            w.multibody_joints.insert(root, a, hinge(0.0), true);
            w.multibody_joints.insert(a, b, hinge(0.25), true);
            for _ in 0..steps_per_s {
                w.step();
            }
            let at = |h| w.bodies.get(h).map_or(Vec3::NAN, |r: &RigidBody| r.translation());
            (at(a), at(b))
        };
        let reference = swing(false, 2400);
        let (ours, rapier) = (swing(true, 240), swing(false, 240));
        let off = |p: (Vec3, Vec3)| (p.0 - reference.0).length().max((p.1 - reference.1).length());
        let (e_ours, e_rapier) = (off(ours), off(rapier));
        assert!(ours != rapier, "the switch changed nothing: {ours:?}");
        // released at x = 0.75 m, the second link swings through and up the other side
        assert!(reference.1.x < -0.5, "the pendulum did not swing: {reference:?}");
        assert!(e_ours <= 1.5 * e_rapier, "per step {e_ours} m from the reference, per substep {e_rapier} m");
    }
}
