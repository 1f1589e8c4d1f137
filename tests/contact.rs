//! Contact with obstacles (IPC barrier, CCD-filtered line search, lagged friction):
//! derivatives against central finite differences, the step filter, and no penetration in
//! any Newton iterate, checked by instrumenting the term the solver sees.
#![allow(clippy::needless_range_loop)] // dense index math reads best as written

use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use springnet::integrate::{ImplicitEuler, Integrator, Newmark, NewmarkParameters, State};
use springnet::network::Network;
use springnet::physics::assembly::HessianPattern;
use springnet::physics::contact::{
    barrier, resting_distance, Contact, ContactParameters, Obstacle, Shape, CCD_FRACTION,
};
use springnet::solve::{IncrementalPotential, NewtonSettings, NewtonSolver, PotentialTerm};
use std::sync::Mutex;

fn plane(point: &[f64], normal: &[f64], friction: f64) -> Obstacle {
    let length = normal.iter().map(|c| c * c).sum::<f64>().sqrt();
    Obstacle {
        shape: Shape::Plane {
            point: point.to_vec(),
            normal: normal.iter().map(|c| c / length).collect(),
        },
        friction,
    }
}

fn sphere(center: &[f64], radius: f64, friction: f64) -> Obstacle {
    Obstacle {
        shape: Shape::Sphere {
            center: center.to_vec(),
            radius,
        },
        friction,
    }
}

fn parameters(distance: f64, stiffness: f64) -> ContactParameters {
    ContactParameters {
        distance,
        stiffness,
        friction_velocity: 1e-3,
    }
}

/// Two nodes joined by a spring (node 0 fixed far away), so node 1's whole block is in
/// the Hessian pattern.
fn anchored_node(dim: usize, at: &[f64]) -> Network {
    let mut x = vec![0.0; dim];
    x[dim - 1] = 10.0;
    x.extend_from_slice(at);
    Network::new(dim, x, &[(0, 1, 5.0)], vec![1.0, 1.0], &[0], vec![0.0; dim]).unwrap()
}

/// The contact term's energy, gradient and Hessian block of node 1 at `x`.
fn evaluate(contact: &Contact, pattern: &HessianPattern, x: &[f64]) -> (f64, Vec<f64>, Vec<f64>) {
    let mut gradient = vec![0.0; x.len()];
    contact.add_gradient(x, &mut gradient);
    let mut values = vec![0.0; pattern.nnz()];
    contact.add_hessian(x, pattern, &mut values);
    (contact.energy(x), gradient, values)
}

/// Node 1's Hessian block (full, from the lower triangle) out of `values`.
fn block(pattern: &HessianPattern, values: &[f64], dim: usize) -> Vec<Vec<f64>> {
    let mut h = vec![vec![0.0; dim]; dim];
    for a in 0..dim {
        for b in 0..=a {
            let v = values[pattern.slot(a, b).expect("node 1 has a spring: full block")];
            h[a][b] = v;
            h[b][a] = v;
        }
    }
    h
}

/// Central differences of the energy (gradient) and the gradient (Hessian) of node 1,
/// against the term's own; `correction(x)` is what the exact Hessian has beyond the
/// projected one (the sphere's clamped curvature term).
fn check_against_differences(
    contact: &Contact,
    pattern: &HessianPattern,
    x: &[f64],
    correction: &dyn Fn(&[f64]) -> Vec<Vec<f64>>,
) {
    let dim = x.len() / 2;
    let h = 1e-7 * contact.parameters().distance;
    let (_, gradient, values) = evaluate(contact, pattern, x);
    let hessian = block(pattern, &values, dim);
    let extra = correction(x);
    let scale = hessian
        .iter()
        .flatten()
        .chain(&extra.concat())
        .fold(1e-9f64, |m, v| m.max(v.abs()));
    let force_scale = gradient.iter().fold(1e-12f64, |m, v| m.max(v.abs()));
    for b in 0..dim {
        let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
        plus[dim + b] += h;
        minus[dim + b] -= h;
        let fd = (contact.energy(&plus) - contact.energy(&minus)) / (2.0 * h);
        assert_abs_diff_eq!(gradient[dim + b], fd, epsilon = 1e-5 * force_scale);
        let (_, gp, _) = evaluate(contact, pattern, &plus);
        let (_, gm, _) = evaluate(contact, pattern, &minus);
        for a in 0..dim {
            let fd = (gp[dim + a] - gm[dim + a]) / (2.0 * h);
            assert!(
                (hessian[a][b] + extra[a][b] - fd).abs() <= 1e-5 * scale,
                "H[{a}][{b}] = {} against {fd} at x = {x:?}",
                hessian[a][b] + extra[a][b]
            );
        }
    }
    // Positive semi-definite: every Rayleigh quotient over a spread of directions ≥ 0.
    for k in 0..64 {
        let t = k as f64 * 0.731;
        let v: Vec<f64> = (0..dim).map(|a| (t * (a as f64 + 1.3)).sin()).collect();
        let q: f64 = (0..dim)
            .map(|a| (0..dim).map(|b| v[a] * hessian[a][b] * v[b]).sum::<f64>())
            .sum();
        assert!(q >= -1e-12 * scale, "block not PSD: vᵀHv = {q}");
    }
}

fn no_correction(dim: usize) -> impl Fn(&[f64]) -> Vec<Vec<f64>> {
    move |_| vec![vec![0.0; dim]; dim]
}

#[test]
fn barrier_derivatives_match_central_differences() {
    // b(d) = −κ (d − d̂)² ln(d/d̂) (Li et al. 2020, eq. 6); b′ and b″ by differences.
    let (dhat, kappa) = (1e-3, 7.0);
    for k in 1..200 {
        let d = dhat * k as f64 / 200.0;
        let h = 1e-6 * d;
        let (b, slope, curvature) = barrier(d, dhat, kappa);
        assert!(b >= 0.0 && slope <= 0.0 && curvature >= 0.0);
        let fd_slope = (barrier(d + h, dhat, kappa).0 - barrier(d - h, dhat, kappa).0) / (2.0 * h);
        let fd_curv = (barrier(d + h, dhat, kappa).1 - barrier(d - h, dhat, kappa).1) / (2.0 * h);
        assert_abs_diff_eq!(slope, fd_slope, epsilon = 1e-6 * slope.abs().max(1e-9));
        assert_abs_diff_eq!(
            curvature,
            fd_curv,
            epsilon = 1e-6 * curvature.abs().max(1e-9)
        );
    }
    // C² at d̂ (value, slope and curvature all vanish there), zero beyond.
    let (b, slope, curvature) = barrier(dhat * (1.0 - 1e-9), dhat, kappa);
    assert!(b.abs() < 1e-20 && slope.abs() < 1e-12 && curvature.abs() < 1e-6);
    assert_eq!(barrier(2.0 * dhat, dhat, kappa), (0.0, 0.0, 0.0));
}

#[test]
fn plane_barrier_matches_differences_in_2d_and_3d() {
    for dim in [2, 3] {
        let normal: Vec<f64> = (0..dim).map(|a| [0.3, 1.0, -0.4][a]).collect();
        let obstacle = plane(&vec![0.1; dim], &normal, 0.0);
        for depth in [0.05, 0.3, 0.9] {
            let dhat = 1e-2;
            // A point at distance depth·d̂ along the unit normal, shifted along the plane.
            let n = match &obstacle.shape {
                Shape::Plane { normal, .. } => normal.clone(),
                _ => unreachable!(),
            };
            let at: Vec<f64> = (0..dim).map(|a| 0.1 + depth * dhat * n[a]).collect();
            let network = anchored_node(dim, &at);
            let pattern = HessianPattern::new(&network);
            let contact = Contact::new(&network, vec![obstacle.clone()], parameters(dhat, 3.0));
            assert_abs_diff_eq!(obstacle.distance(&at), depth * dhat, epsilon = 1e-15);
            check_against_differences(
                &contact,
                &pattern,
                network.initial_positions(),
                &no_correction(dim),
            );
        }
    }
}

#[test]
fn sphere_barrier_matches_differences_less_its_clamped_curvature() {
    for dim in [2, 3] {
        let center = vec![0.2; dim];
        let (radius, dhat, kappa) = (0.5, 0.05, 2.0);
        let obstacle = sphere(&center, radius, 0.0);
        for depth in [0.1, 0.5, 0.95] {
            let direction: Vec<f64> = (0..dim).map(|a| [0.6, 0.8, 0.0][a]).collect();
            let at: Vec<f64> = (0..dim)
                .map(|a| center[a] + (radius + depth * dhat) * direction[a])
                .collect();
            let network = anchored_node(dim, &at);
            let pattern = HessianPattern::new(&network);
            let contact = Contact::new(&network, vec![obstacle.clone()], parameters(dhat, kappa));
            // The exact Hessian adds b′ (I − n nᵀ)/|x − c|, negative semi-definite.
            let curvature = |x: &[f64]| {
                let p = &x[dim..];
                let r: Vec<f64> = (0..dim).map(|a| p[a] - center[a]).collect();
                let length = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                let (_, slope, _) = barrier(length - radius, dhat, kappa);
                (0..dim)
                    .map(|a| {
                        (0..dim)
                            .map(|b| {
                                let delta = if a == b { 1.0 } else { 0.0 };
                                slope * (delta - r[a] * r[b] / (length * length)) / length
                            })
                            .collect()
                    })
                    .collect()
            };
            check_against_differences(&contact, &pattern, network.initial_positions(), &curvature);
        }
    }
}

#[test]
fn lagged_friction_matches_differences_below_and_above_the_smoothing() {
    // D = μ λ f₀(‖T(x − xₙ)‖) (Li et al. 2020, eq. 14–16), λ and T fixed at xₙ.
    for dim in [2, 3] {
        for obstacle in [
            plane(
                &vec![0.0; dim],
                &(0..dim).map(|a| [0.2, 1.0, 0.1][a]).collect::<Vec<_>>(),
                0.4,
            ),
            sphere(&vec![0.0; dim], 1.0, 0.4),
        ] {
            let dhat = 1e-2;
            let up: Vec<f64> = (0..dim).map(|a| if a == 1 { 1.0 } else { 0.0 }).collect();
            let start: Vec<f64> = match &obstacle.shape {
                Shape::Plane { normal, .. } => normal.iter().map(|n| 0.4 * dhat * n).collect(),
                Shape::Sphere { radius, .. } => {
                    up.iter().map(|u| (radius + 0.4 * dhat) * u).collect()
                }
            };
            let network = anchored_node(dim, &start);
            let pattern = HessianPattern::new(&network);
            let mut contact = Contact::new(&network, vec![obstacle.clone()], parameters(dhat, 3.0));
            let dt = 0.01;
            contact.begin_step(network.initial_positions(), dt);
            let epsilon = 1e-3 * dt;
            // Tangential moves below and above ε = ε_v Δt, plus a little normal motion.
            for slide in [0.3 * epsilon, 0.9 * epsilon, 2.0 * epsilon, 20.0 * epsilon] {
                let mut x = network.initial_positions().to_vec();
                x[dim] += slide;
                if dim == 3 {
                    x[dim + 2] -= 0.5 * slide;
                }
                // Off the surface along its normal (not through u = 0, where the
                // gradient's |u| u is not twice differentiable).
                let mut n = vec![0.0; dim];
                obstacle.normal_at(&x[dim..], &mut n);
                for a in 0..dim {
                    x[dim + a] += 0.01 * dhat * n[a];
                }
                // The sphere's barrier curvature, clamped, is the only non-exact part.
                let correction = |x: &[f64]| -> Vec<Vec<f64>> {
                    match &obstacle.shape {
                        Shape::Sphere { center, radius } => {
                            let p = &x[dim..];
                            let r: Vec<f64> = (0..dim).map(|a| p[a] - center[a]).collect();
                            let length = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                            let (_, slope, _) = barrier(length - radius, dhat, 3.0);
                            (0..dim)
                                .map(|a| {
                                    (0..dim)
                                        .map(|b| {
                                            let delta = if a == b { 1.0 } else { 0.0 };
                                            slope * (delta - r[a] * r[b] / (length * length))
                                                / length
                                        })
                                        .collect()
                                })
                                .collect()
                        }
                        _ => vec![vec![0.0; dim]; dim],
                    }
                };
                check_against_differences(&contact, &pattern, &x, &correction);
                assert!(contact.friction_energy(&x) > 0.0);
            }
        }
    }
}

#[test]
fn the_step_filter_closes_exactly_the_allowed_fraction() {
    // Plane: d(α) = d₀ + α n·Δx, so α* = (1 − s) d₀ / (−n·Δx) leaves d = s d₀.
    let p = plane(&[0.0, 0.0], &[0.0, 2.0], 0.0);
    let (x, dx) = ([0.3, 0.5], [1.0, -10.0]);
    let alpha = p.max_step(&x, &dx, CCD_FRACTION);
    assert_abs_diff_eq!(alpha, 0.9 * 0.5 / 10.0, epsilon = 1e-15);
    let moved = [x[0] + alpha * dx[0], x[1] + alpha * dx[1]];
    assert_abs_diff_eq!(p.distance(&moved), CCD_FRACTION * 0.5, epsilon = 1e-15);
    assert_eq!(p.max_step(&x, &[0.0, 3.0], CCD_FRACTION), 1.0);
    // Sphere: the smaller root of |y + α Δx|² = (r + s d₀)².
    let s = sphere(&[0.0, 0.0, 0.0], 1.0, 0.0);
    let (x, dx) = ([0.0, 0.0, 2.0], [0.1, 0.0, -5.0]);
    let alpha = s.max_step(&x, &dx, CCD_FRACTION);
    let moved: Vec<f64> = (0..3).map(|a| x[a] + alpha * dx[a]).collect();
    assert_abs_diff_eq!(s.distance(&moved), CCD_FRACTION * 1.0, epsilon = 1e-12);
    // A path that grazes past: no limit.
    assert_eq!(s.max_step(&x, &[5.0, 0.0, -0.1], CCD_FRACTION), 1.0);
}

/// The contact term, recording the smallest signed distance of any node from any
/// obstacle at every point the solver evaluates (every iterate and line-search trial).
#[derive(Debug)]
struct Watched {
    contact: Contact,
    closest: Mutex<f64>,
    evaluations: Mutex<usize>,
    failures: Mutex<usize>,
}

impl Watched {
    fn new(contact: Contact) -> Self {
        Self {
            contact,
            closest: Mutex::new(f64::INFINITY),
            evaluations: Mutex::new(0),
            failures: Mutex::new(0),
        }
    }
    fn see(&self, x: &[f64]) {
        if let Some((_, _, d)) = self.contact.nearest(x) {
            let mut closest = self.closest.lock().unwrap();
            *closest = closest.min(d);
        }
        *self.evaluations.lock().unwrap() += 1;
    }
}

impl PotentialTerm for Watched {
    fn energy(&self, x: &[f64]) -> f64 {
        self.see(x);
        self.contact.energy(x)
    }
    fn add_gradient(&self, x: &[f64], gradient: &mut [f64]) {
        self.see(x);
        self.contact.add_gradient(x, gradient);
    }
    fn add_hessian(&self, x: &[f64], pattern: &HessianPattern, values: &mut [f64]) {
        self.see(x);
        self.contact.add_hessian(x, pattern, values);
    }
    fn max_step(&self, x: &[f64], direction: &[f64]) -> f64 {
        self.contact.max_step(x, direction)
    }
}

/// Implicit Euler by hand on the Newton core with the watched term: `steps` steps of
/// `dt`; the state after each. A step whose solve fails is retaken as two halves (as
/// `simulate::run` does), up to 8 times; failed solves are counted in `failures`.
fn watched_implicit_euler(
    network: &Network,
    watched: &mut Watched,
    velocity: &[f64],
    dt: f64,
    steps: usize,
) -> Vec<Vec<f64>> {
    let settings = NewtonSettings {
        tolerance: 1e-6,
        max_iterations: 200,
        ..NewtonSettings::default()
    };
    let mut solver = NewtonSolver::try_new(network, settings).unwrap();
    let mut x = network.initial_positions().to_vec();
    let mut v = velocity.to_vec();
    let mut states = Vec::new();
    for _ in 0..steps {
        step_halving(network, &mut solver, watched, &mut x, &mut v, dt, 8);
        states.push(x.clone());
    }
    states
}

fn step_halving(
    network: &Network,
    solver: &mut NewtonSolver,
    watched: &mut Watched,
    x: &mut [f64],
    v: &mut [f64],
    dt: f64,
    halvings: usize,
) {
    watched.contact.begin_step(x, dt);
    let predictor: Vec<f64> = x.iter().zip(v.iter()).map(|(x, v)| x + dt * v).collect();
    let start = x.to_vec();
    let term: &dyn PotentialTerm = watched;
    let phi = IncrementalPotential {
        terms: &[term],
        ..IncrementalPotential::new(network, &predictor, 1.0 / (dt * dt))
    };
    match solver.solve(&phi, x) {
        Ok(_) => {
            for dof in 0..x.len() {
                v[dof] = (x[dof] - start[dof]) / dt;
            }
        }
        Err(e) => {
            *watched.failures.lock().unwrap() += 1;
            assert!(halvings > 0, "the step fails at dt = {dt}: {e}");
            x.copy_from_slice(&start);
            for _ in 0..2 {
                step_halving(network, solver, watched, x, v, 0.5 * dt, halvings - 1);
            }
        }
    }
}

/// A small triangle (2D) or tetrahedron (3D) of springs above the origin.
fn cell(dim: usize, height: f64, size: f64) -> Network {
    let (x, springs): (Vec<f64>, Vec<(usize, usize, f64)>) = if dim == 2 {
        (
            vec![0.0, height, size, height, 0.5 * size, height + size],
            vec![(0, 1, 1e3), (1, 2, 1e3), (0, 2, 1e3)],
        )
    } else {
        (
            vec![
                0.0,
                0.0,
                height,
                size,
                0.0,
                height,
                0.0,
                size,
                height,
                0.0,
                0.0,
                height + size,
            ],
            vec![
                (0, 1, 1e3),
                (0, 2, 1e3),
                (0, 3, 1e3),
                (1, 2, 1e3),
                (1, 3, 1e3),
                (2, 3, 1e3),
            ],
        )
    };
    let nodes = x.len() / dim;
    let mut gravity = vec![0.0; dim];
    gravity[dim - 1] = -9.81;
    Network::new(dim, x, &springs, vec![0.1; nodes], &[], gravity).unwrap()
}

#[test]
fn a_node_at_100_m_per_s_does_not_tunnel_through_a_plane_at_dt_0_01() {
    // One step would carry it 1 m past a floor 0.05 m below.
    let network = Network::new(2, vec![0.0, 0.05], &[], vec![1.0], &[], vec![0.0, -9.81]).unwrap();
    let contact = Contact::new(
        &network,
        vec![plane(&[0.0, 0.0], &[0.0, 1.0], 0.0)],
        parameters(1e-3, 0.0f64.max(Contact::default_stiffness(&network, 1e-3))),
    );
    let mut watched = Watched::new(contact);
    let states = watched_implicit_euler(&network, &mut watched, &[0.0, -100.0], 0.01, 20);
    let closest = *watched.closest.lock().unwrap();
    assert!(
        closest > 0.0,
        "a Newton iterate reached the floor: d = {closest}"
    );
    assert!(*watched.evaluations.lock().unwrap() > 40);
    assert!(states.iter().all(|x| x[1] > 0.0));
    // And it stopped at the floor (implicit Euler takes the kinetic energy out).
    assert!(states.last().unwrap()[1] < 1e-3);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn no_newton_iterate_ever_crosses_an_obstacle(
        dim in 2usize..=3,
        use_sphere in any::<bool>(),
        speed in 1.0f64..100.0,
        angle in -1.2f64..1.2,
        tilt in -0.5f64..0.5,
        dt in 1e-3f64..0.1,
        height in 0.01f64..0.5,
        friction in 0.0f64..0.8,
    ) {
        let network = cell(dim, height, 0.1);
        let mut up = vec![0.0; dim];
        up[dim - 1] = 1.0;
        let obstacle = if use_sphere {
            // A ball under the cell, its top `height` below the lowest node.
            let mut center = vec![0.03; dim];
            center[dim - 1] = -0.3;
            sphere(&center, 0.3, friction)
        } else {
            let mut normal = up.clone();
            normal[0] = tilt;
            plane(&vec![0.0; dim], &normal, friction)
        };
        let contact = Contact::new(&network, vec![obstacle], parameters(1e-3, Contact::default_stiffness(&network, 1e-3)));
        prop_assume!(contact.nearest(network.initial_positions()).unwrap().2 > 0.0);
        let mut v = vec![0.0; network.dof_count()];
        for n in 0..network.node_count() {
            v[n * dim] = speed * angle.sin();
            v[n * dim + dim - 1] = -speed * angle.cos();
        }
        let mut watched = Watched::new(contact);
        let states = watched_implicit_euler(&network, &mut watched, &v, dt, 6);
        let closest = *watched.closest.lock().unwrap();
        prop_assert!(closest > 0.0, "an iterate reached the obstacle: d = {}", closest);
        for x in &states {
            prop_assert!(watched.contact.nearest(x).unwrap().2 > 0.0);
        }
    }
}

/// A free node dropped from `height` above a floor, stepped by `integrator`: its states.
fn drop_onto_floor(
    integrator: &mut dyn Integrator,
    network: &Network,
    dt: f64,
    steps: usize,
) -> Vec<State> {
    let mut state = State::initial(network);
    (0..steps)
        .map(|_| {
            integrator
                .step(network, &mut state, dt)
                .expect("the step converges");
            state.clone()
        })
        .collect()
}

#[test]
fn a_dropped_mass_comes_to_rest_where_the_barrier_holds_its_weight() {
    // At rest on the floor the barrier's force balances the weight: −b′(d) = m g.
    let (mass, dhat) = (2.0, 1e-3);
    let network = Network::new(2, vec![0.0, 0.2], &[], vec![mass], &[], vec![0.0, -9.81]).unwrap();
    let kappa = Contact::default_stiffness(&network, dhat);
    let contact = || {
        Contact::new(
            &network,
            vec![plane(&[0.0, 0.0], &[0.0, 1.0], 0.0)],
            parameters(dhat, kappa),
        )
    };
    let settings = NewtonSettings {
        tolerance: 1e-9,
        ..NewtonSettings::default()
    };
    let mut euler = ImplicitEuler::try_new(&network, settings)
        .unwrap()
        .with_contact(Some(contact()));
    let mut newmark = Newmark::try_new(&network, settings, NewmarkParameters::default())
        .unwrap()
        .with_contact(Some(contact()))
        .with_damping(20.0);
    for (name, integrator) in [
        ("implicit Euler", &mut euler as &mut dyn Integrator),
        ("Newmark", &mut newmark),
    ] {
        let states = drop_onto_floor(integrator, &network, 1e-3, 4000);
        assert!(
            states.iter().all(|s| s.positions[1] > 0.0),
            "{name} went through"
        );
        let rest = states.last().unwrap();
        let d = rest.positions[1];
        assert!(d < dhat, "{name}: not in contact at d = {d}");
        let (_, slope, _) = barrier(d, dhat, kappa);
        assert_abs_diff_eq!(-slope, mass * 9.81, epsilon = 1e-4 * mass * 9.81);
        assert!(rest.velocities[1].abs() < 1e-6, "{name}: still moving");
    }
}

/// One node resting on a plane through the origin with unit normal `normal`, friction
/// `mu`, gravity `g` downwards, given velocity `v0`: implicit Euler for `steps` steps.
fn slide(normal: [f64; 2], mu: f64, v0: [f64; 2], dt: f64, steps: usize) -> Vec<State> {
    let (mass, dhat, g) = (1.0, 1e-4, 9.81);
    let probe = Network::new(2, vec![0.0, 1.0], &[], vec![mass], &[], vec![0.0, -g]).unwrap();
    let kappa = Contact::default_stiffness(&probe, dhat);
    // Start where the barrier holds the weight's normal component.
    let d = resting_distance(mass * g * normal[1], dhat, kappa);
    let network = Network::new(
        2,
        vec![d * normal[0], d * normal[1]],
        &[],
        vec![mass],
        &[],
        vec![0.0, -g],
    )
    .unwrap()
    .with_initial_velocities(v0.to_vec())
    .unwrap();
    let contact = Contact::new(
        &network,
        vec![plane(&[0.0, 0.0], &normal, mu)],
        parameters(dhat, kappa),
    );
    let settings = NewtonSettings {
        tolerance: 1e-10,
        ..NewtonSettings::default()
    };
    let mut euler = ImplicitEuler::try_new(&network, settings)
        .unwrap()
        .with_contact(Some(contact));
    let mut state = State::initial(&network);
    (0..steps)
        .map(|_| {
            euler
                .step(&network, &mut state, dt)
                .expect("the step converges");
            state.clone()
        })
        .collect()
}

#[test]
fn a_sliding_node_stops_after_v0_squared_over_2_mu_g() {
    // Coulomb friction decelerates a block sliding on level ground at μ g, so it stops
    // after v₀²/(2 μ g) (any mechanics text, e.g. Meriam & Kraige, Dynamics, §3/2).
    // Implicit Euler moves by Δt vₙ₊₁, so it stops short by about v₀Δt/2; the smoothing
    // below ε_v adds ~ε_v²/(μ g), negligible here.
    let (v0, mu, g, dt) = (2.0, 0.5, 9.81, 1e-3);
    let states = slide([0.0, 1.0], mu, [v0, 0.0], dt, 600);
    let expected = v0 * v0 / (2.0 * mu * g);
    let travelled = states.last().unwrap().positions[0];
    assert!(
        (travelled - expected).abs() < 0.02 * expected,
        "stopped after {travelled} m, expected {expected} m"
    );
    assert!(states.last().unwrap().velocities[0].abs() < 1e-3);
    assert!(states.iter().all(|s| s.positions[1] > 0.0));
}

#[test]
fn on_an_incline_it_sticks_when_mu_exceeds_tan_theta_and_else_slides_at_g_sin_minus_mu_cos() {
    // A block on an incline of angle θ stays if μ > tan θ and otherwise accelerates at
    // g (sin θ − μ cos θ) (Meriam & Kraige, Dynamics, sample problem 3/4).
    let theta: f64 = 0.3;
    let normal = [-theta.sin(), theta.cos()];
    let along = [theta.cos(), theta.sin()]; // up the slope
    let (dt, steps) = (1e-3, 1000);
    let time = dt * steps as f64;
    let stuck = slide(normal, 1.2 * theta.tan(), [0.0, 0.0], dt, steps);
    let end = stuck.last().unwrap();
    let moved = end.positions[0] * along[0] + end.positions[1] * along[1];
    // Creep below ε_v = 1e-3 m/s: under ε_v · t.
    assert!(moved.abs() < 1e-3 * time, "crept {moved} m in {time} s");
    let mu = 0.5 * theta.tan();
    let sliding = slide(normal, mu, [0.0, 0.0], dt, steps);
    let v = &sliding.last().unwrap().velocities;
    let speed_down = -(v[0] * along[0] + v[1] * along[1]);
    let expected = 9.81 * (theta.sin() - mu * theta.cos()) * time;
    assert!(
        (speed_down - expected).abs() < 0.01 * expected,
        "slides at {speed_down} m/s after {time} s, expected {expected}"
    );
}

#[test]
fn a_sheet_at_rest_on_the_ground_is_held_by_its_weight_to_the_solver_tolerance() {
    // Static equilibrium: Σ normal forces = Σ m g, up to the residual (each node's
    // vertical residual is part of ‖r‖, so |Σ N − W| ≤ √n ‖r‖).
    let (n, spacing, dhat) = (6, 0.1, 1e-3);
    let mut x = Vec::new();
    let mut springs = Vec::new();
    for j in 0..n {
        for i in 0..n {
            x.extend_from_slice(&[i as f64 * spacing, j as f64 * spacing, 0.5 * dhat]);
            let k = j * n + i;
            if i + 1 < n {
                springs.push((k, k + 1, 100.0));
            }
            if j + 1 < n {
                springs.push((k, k + n, 100.0));
            }
        }
    }
    let masses: Vec<f64> = (0..n * n).map(|k| 0.01 * (1.0 + (k % 3) as f64)).collect();
    let weight: f64 = masses.iter().sum::<f64>() * 9.81;
    let network = Network::new(3, x, &springs, masses, &[], vec![0.0, 0.0, -9.81]).unwrap();
    let kappa = Contact::default_stiffness(&network, dhat);
    let contact = Contact::new(
        &network,
        vec![plane(&[0.0, 0.0, 0.0], &[0.0, 0.0, 1.0], 0.3)],
        parameters(dhat, kappa),
    );
    let settings = NewtonSettings {
        tolerance: 1e-10,
        max_iterations: 200,
        ..NewtonSettings::default()
    };
    let term: &dyn PotentialTerm = &contact;
    let eq = springnet::analysis::equilibrium_with(
        &network,
        settings,
        network.initial_positions(),
        None,
        &[term],
    )
    .unwrap();
    let loads = contact.loads(&eq.positions);
    assert_eq!(loads[0].active, n * n);
    let bound = (3.0 * (n * n) as f64).sqrt() * eq.residual_norm + 1e-12 * weight;
    assert!(
        (loads[0].normal_force - weight).abs() <= bound,
        "normal force {} N against weight {weight} N (residual {:e})",
        loads[0].normal_force,
        eq.residual_norm
    );
}
