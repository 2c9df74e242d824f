//! The clasp gripper's holding capacity in closed form (`robots/gripper.urdf`): what a load on
//! the clasp can reach before the probe ball slides out of its seat, from the grip force, the
//! grooves' geometry and the friction. `handclasp validate` (`clasp-pull-out`) checks it
//! against the simulation, and a scene's `disturbance.capacity_fraction` sizes a load by it.
//!
//! The gripper: two fingers close along the clasp frame's y axis, each pushed onto the ball
//! with the grip force `F` (a force-controlled drive) and held at their mean position by a
//! stiff synchronising servo, so the pair moves together along y but opens and closes only
//! against `F`. Finger 1's face is a 90° V-groove running along z (its walls' normals are at
//! 45° to y in the x-y plane: it centres the ball in x); finger 2's runs along x (it centres
//! the ball in z). Each groove wall touches the ball once, with normal force `N = F / sqrt 2`
//! when unloaded; `mu` is the finger–probe friction (finger x probe, as the contacts combine
//! them).
//!
//! - Along x and along z (across one finger's groove, along the other's): the ball escapes by
//!   sliding up one wall of the crossing groove while both fingers open together against
//!   their drives. By virtual work, with the ball moving `g` along the load as the fingers'
//!   gap opens by `g`: the drives take `F g`; the sliding wall, whose normal force grows to
//!   `sqrt 2 F / (1 - mu)` to keep the finger's force along y at `F`, dissipates
//!   `mu sqrt 2 F / (1 - mu) sqrt 2 g`; the other finger's two contacts slide `g` along its
//!   groove, dissipating `mu sqrt 2 F g`. So the capacity is
//!   `F (1 + mu) / (1 - mu) + sqrt 2 mu F` (12.5 N at 8 N and mu = 0.15).
//! - Along y (the closing axis): the synchronising servo carries the load from the palm to
//!   both fingers in equal shares, adding `L / 2` to one finger's contact force and taking it
//!   from the other's; the unloaded finger lets go at `L = 2 F`.
//!
//! This holds for `mu < 1`; at `mu >= 1` the wedge along x and z locks (infinite capacity).

/// The clasp's capacity (N) along its x, y and z axes for a grip force `grip_n` (N) per
/// finger and the combined finger–probe friction `mu`.
pub fn clasp_capacity_n(grip_n: f64, mu: f64) -> [f64; 3] {
    let across = if mu < 1.0 {
        grip_n * (1.0 + mu) / (1.0 - mu) + std::f64::consts::SQRT_2 * mu * grip_n
    } else {
        f64::INFINITY
    };
    [across, 2.0 * grip_n, across]
}

#[cfg(test)]
mod tests {
    use super::clasp_capacity_n;

    #[test]
    fn frictionless_capacity_is_the_grip_across_and_twice_it_along_the_closing_axis() {
        assert_eq!(clasp_capacity_n(8.0, 0.0), [8.0, 16.0, 8.0]);
        let c = clasp_capacity_n(8.0, 0.15);
        assert!((c[0] - 12.521).abs() < 1e-3, "{c:?}");
        assert!(clasp_capacity_n(8.0, 1.0)[0].is_infinite());
    }
}
