//! # springnet
//!
//! Mass-spring networks integrated in time on one verified Newton core.
//!
//! ## The model
//! Nodes `x ∈ ℝᴰ` (D = 2 or 3, SI units) carry masses `m`; springs `(i, j, k)` join them
//! with stiffness `k` (N) and a rest length `l` (m) taken from the initial positions.
//! A spring's energy is `E = ½ k l ε²` with strain `ε = |xᵢ − xⱼ| / l − 1`, so its force
//! has magnitude `k ε`. Gravity `g` (default `[0, −9.81]` or `[0, 0, −9.81]` m/s²) acts
//! on every node; fixed nodes do not move. DOFs are numbered `[x0, y0, x1, y1, …]`.
//!
//! ## The method
//! Implicit Euler finds `xₙ₊₁` as the minimiser of the incremental potential
//!
//! ```text
//! Φ(x) = 1/(2Δt²) ‖x − xₙ − Δt vₙ‖²_M + E(x) − f_ext·x
//! ```
//!
//! by Newton's method with a backtracking line search ([`solve::newton`]), on a sparse
//! Hessian whose pattern and symbolic Cholesky factorisation are built once per run
//! ([`physics::assembly`], [`solve::linear`]). The Newton matrix uses the projected
//! spring Hessian ([`physics::spring`]) so that it stays positive definite when springs
//! are compressed. Newmark-β is the same solve with another predictor and weight; the
//! explicit methods (forward and symplectic Euler, velocity Verlet) need the force only;
//! the static equilibrium drops the inertia term ([`integrate`], [`analysis`]).
//!
//! ## Data flow
//! ```text
//! files → Network → Integrator (Newton + sparse Cholesky) → frames → writers
//! ```
//!
//! ## Example
//! A 1 kg mass hanging from a spring of stiffness 100 N and rest length 1 m settles
//! where `k ε = m g`:
//!
//! ```
//! use springnet::integrate::{ImplicitEuler, Integrator, State};
//! use springnet::network::{default_gravity, Network};
//! use springnet::solve::NewtonSettings;
//!
//! let network = Network::new(
//!     2,
//!     vec![0.0, 0.0, 0.0, -1.0],      // node 0 at the origin, node 1 one metre below
//!     &[(0, 1, 100.0)],               // k = 100 N
//!     vec![1.0, 1.0],                 // 1 kg each
//!     &[0],                           // node 0 fixed
//!     default_gravity(2),
//! )?;
//! let mut euler = ImplicitEuler::try_new(&network, NewtonSettings::default())?;
//! let mut state = State::at_rest(&network);
//! for _ in 0..2000 {
//!     euler.step(&network, &mut state, 0.05)?;
//! }
//! let stretch = 9.81 / 100.0; // ε = m g / k
//! assert!((state.positions[3] + 1.0 + stretch).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod beside;
pub mod compare;
pub mod generate;
pub mod integrate;
pub mod interrupt;
pub mod io;
pub mod limits;
pub mod network;
pub mod physics;
pub mod plot;
pub mod plural;
pub mod progress;
pub mod reference;
pub mod runner;
pub mod session;
pub mod simulate;
pub mod solve;
pub mod warnings;

pub use integrate::{Integrator, Method, State};
pub use io::output::{RunStatus, Summary};
pub use io::scenario::Scenario;
pub use network::Network;
pub use runner::run_scenario;
