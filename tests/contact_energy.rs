//! The energy bookkeeping with obstacles: the barrier energy (energy.csv's `contact`) and
//! the work friction took out (`friction`) close the balance that `energy_drift`
//! measures ([`Energies::balance`]).

use springnet::analysis::Energies;
use springnet::integrate::{ImplicitEuler, Integrator, Newmark, NewmarkParameters, State};
use springnet::network::Network;
use springnet::physics::contact::{resting_distance, Contact, ContactParameters, Obstacle, Shape};
use springnet::solve::NewtonSettings;

const G: f64 = 9.81;

fn floor(friction: f64) -> Obstacle {
    Obstacle {
        shape: Shape::Plane {
            point: vec![0.0, 0.0],
            normal: vec![0.0, 1.0],
        },
        friction,
    }
}

fn settings() -> NewtonSettings {
    NewtonSettings {
        tolerance: 1e-11,
        max_iterations: 100,
        ..NewtonSettings::default()
    }
}

/// One node of mass 1 kg at `y` above a floor of friction `mu`, moving at `v0`, with
/// barrier reach `dhat` and the default κ.
fn node_over_floor(y: f64, v0: [f64; 2], mu: f64, dhat: f64) -> (Network, Contact) {
    let network = Network::new(2, vec![0.0, y], &[], vec![1.0], &[], vec![0.0, -G])
        .unwrap()
        .with_initial_velocities(v0.to_vec())
        .unwrap();
    let kappa = Contact::default_stiffness(&network, dhat);
    let contact = Contact::new(
        &network,
        vec![floor(mu)],
        ContactParameters {
            distance: dhat,
            stiffness: kappa,
            friction_velocity: 1e-3,
        },
    );
    (network, contact)
}

/// `steps` of `dt` with `integrator`: the largest `|balance − balance₀|` (J) and the
/// largest barrier energy (J) over the steps, and the last state.
fn run(
    integrator: &mut dyn Integrator,
    network: &Network,
    contact: &Contact,
    dt: f64,
    steps: usize,
) -> (f64, f64, State) {
    let mut state = State::initial(network);
    let start = Energies::with_contact(network, &state, Some(contact)).balance();
    let (mut drift, mut deepest): (f64, f64) = (0.0, 0.0);
    for _ in 0..steps {
        integrator
            .step(network, &mut state, dt)
            .expect("the step converges");
        let e = Energies::with_contact(network, &state, Some(contact));
        drift = drift.max((e.balance() - start).abs());
        deepest = deepest.max(e.contact);
    }
    (drift, deepest, state)
}

fn newmark(network: &Network, contact: &Contact) -> Newmark {
    Newmark::try_new(network, settings(), NewmarkParameters::default())
        .unwrap()
        .with_contact(Some(contact.clone()))
}

/// A 1 kg node resting on a floor of friction `mu` (barrier reach `dhat`, default κ)
/// where the barrier holds its weight, sliding at `v0`.
fn sliding_node(v0: f64, mu: f64, dhat: f64) -> (Network, Contact) {
    let (probe, _) = node_over_floor(1.0, [0.0, 0.0], mu, dhat);
    let kappa = Contact::default_stiffness(&probe, dhat);
    node_over_floor(resting_distance(G, dhat, kappa), [v0, 0.0], mu, dhat)
}

#[test]
fn a_newmark_bounce_keeps_the_balance_with_the_barrier_energy_to_second_order() {
    // The trapezoidal rule (β = ¼, γ = ½) is second order and conserves the energy of a
    // linear system exactly (Hughes, "The Finite Element Method", §9.1.2); on the
    // nonlinear barrier its energy error is O(Δt²). A 1 kg node dropped from 2 cm onto a
    // floor with d̂ = 1 cm bounces for 1 s (about 4 bounces): kinetic + gravity +
    // barrier energy stays put to 2e-3 of the drop's energy at Δt = 0.5 ms, a quarter of
    // it at Δt = 1 ms. Measured: 7.16e-3 and 1.84e-3 (ratio 3.9).
    let (network, contact) = node_over_floor(0.02, [0.0, 0.0], 0.0, 0.01);
    let drop_energy = G * 0.02;
    let drift = |dt: f64| {
        let steps = (1.0 / dt).round() as usize;
        let (drift, deepest, state) = run(
            &mut newmark(&network, &contact),
            &network,
            &contact,
            dt,
            steps,
        );
        // It bounced: the barrier held most of the drop's energy at the deepest point,
        // so a balance without it would be off by that much.
        assert!(
            deepest > 0.5 * drop_energy,
            "barrier energy only {deepest} J"
        );
        assert!(state.positions[1] > 0.0);
        drift / drop_energy
    };
    let (coarse, fine) = (drift(1e-3), drift(5e-4));
    assert!(fine < 2e-3, "relative drift {fine} at Δt = 0.5 ms");
    let order = (coarse / fine).log2();
    assert!(
        (1.7..2.3).contains(&order),
        "observed order {order} ({coarse} → {fine})"
    );
}

#[test]
fn newmark_friction_takes_exactly_the_kinetic_energy_of_a_sliding_node() {
    // A block sliding at v₀ on level ground with Coulomb friction μ stops after
    // v₀²/(2 μ g) (Meriam & Kraige, Dynamics, §3/2), friction having done the work ½ m v₀².
    // Newmark applies the lagged friction force F as a whole impulse Δt F; with β = ¼,
    // γ = ½ the kinetic energy it takes per step is exactly F·Δx, the friction column's
    // increment, so the balance closes to rounding.
    let (v0, mu, dt) = (2.0, 0.5, 1e-3);
    let (network, contact) = sliding_node(v0, mu, 1e-4);
    let (drift, _, state) = run(
        &mut newmark(&network, &contact),
        &network,
        &contact,
        dt,
        600,
    );
    let e = Energies::with_contact(&network, &state, Some(&contact));
    let kinetic0 = 0.5 * v0 * v0;
    assert!(state.velocities[0].abs() < 1e-9, "still sliding");
    assert!(
        (e.friction - kinetic0).abs() < 1e-9 * kinetic0,
        "friction did {} J, the node had {kinetic0} J",
        e.friction
    );
    assert!(drift < 1e-10 * kinetic0, "balance drifted {drift} J");
    let stop = v0 * v0 / (2.0 * mu * G);
    let travelled = state.positions[0];
    assert!(
        (travelled - stop).abs() < 1e-4 * stop,
        "stopped after {travelled} m, expected {stop} m"
    );
}

#[test]
fn implicit_euler_friction_takes_the_kinetic_energy_less_the_methods_own_damping() {
    // Implicit Euler moves by Δt vₙ₊₁: friction's work per step is μ m g Δt vₙ₊₁ while the
    // kinetic energy drops by μ m g Δt (vₙ + vₙ₊₁)/2, so over the slide the method itself
    // takes μ m g Δt v₀/2 (a share μ g Δt/v₀ of ½ m v₀²) and friction the rest.
    let (v0, mu, dt) = (2.0, 0.5, 1e-3);
    let (network, contact) = sliding_node(v0, mu, 1e-4);
    let mut euler = ImplicitEuler::try_new(&network, settings())
        .unwrap()
        .with_contact(Some(contact.clone()));
    let (_, _, state) = run(&mut euler, &network, &contact, dt, 600);
    let friction = Energies::with_contact(&network, &state, Some(&contact)).friction;
    let kinetic0 = 0.5 * v0 * v0;
    let expected = kinetic0 * (1.0 - mu * G * dt / v0);
    assert!(
        (friction - expected).abs() < 2e-4 * kinetic0,
        "friction did {friction} J, expected {expected} J"
    );
}
