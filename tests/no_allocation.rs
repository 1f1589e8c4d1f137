//! A step allocates nothing once the integrator is set up. For the implicit methods the
//! Hessian pattern, the symbolic factorisation, the factor, the scratch memory and every
//! vector are sized in `try_new`; the explicit ones own two state buffers.
//!
//! This binary holds a single test, so the counting allocator sees only its thread.

use springnet::generate::hanging_sheet;
use springnet::integrate::{
    integrator_for, ImplicitEuler, Integrator, IntegratorSettings, Method, State,
};
use springnet::solve::{NewtonSettings, Reuse};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn steps_allocate_nothing() {
    implicit_euler_steps_allocate_nothing();
    every_other_method_steps_without_allocating();
}

fn every_other_method_steps_without_allocating() {
    let network = hanging_sheet(20, 20, 0.1, 50.0).unwrap();
    for method in [
        Method::Newmark,
        Method::ForwardEuler,
        Method::SymplecticEuler,
        Method::Verlet,
    ] {
        let settings = IntegratorSettings {
            damping: 0.5,
            ..Default::default()
        };
        let mut integrator = integrator_for(method, &network, &settings).unwrap();
        let mut state = State::at_rest(&network);
        // The first step computes a₀ (Newmark, Verlet) and lets faer warm up.
        integrator.step(&network, &mut state, 1e-3).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for _ in 0..8 {
            integrator.step(&network, &mut state, 1e-3).unwrap();
        }
        let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert_eq!(
            allocations, 0,
            "{method}: {allocations} allocations in 8 steps"
        );
        assert!(
            state.positions[2 * 20 * 19 + 1] < -1.9,
            "{method}: the sheet moved"
        );
    }
}

fn implicit_euler_steps_allocate_nothing() {
    // The smallest sheet is factorised densely, the next simplicially (faer), the large
    // one by supernodes.
    for (n, supernodal) in [(3, false), (6, false), (50, true)] {
        let network = hanging_sheet(n, n, 0.1, 50.0).unwrap();
        // A fresh factorisation every iteration, so that each one is counted.
        let settings = NewtonSettings {
            reuse_factorization: Reuse::Never,
            ..NewtonSettings::default()
        };
        let mut euler = ImplicitEuler::try_new(&network, settings).unwrap();
        let cholesky = euler.newton().cholesky().unwrap();
        assert_eq!(cholesky.is_supernodal(), supernodal, "{n}×{n} sheet");
        let mut state = State::at_rest(&network);
        // The first step may let a dependency initialise itself once: one allocation was
        // seen in the first supernodal factorisation of a process, none after it.
        euler.step(&network, &mut state, 0.02).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut iterations = 0;
        for _ in 0..8 {
            iterations += euler
                .step(&network, &mut state, 0.02)
                .unwrap()
                .newton_iterations;
        }
        let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert!(
            iterations >= 20,
            "Newton did work ({iterations} iterations)"
        );
        assert_eq!(
            allocations, 0,
            "{n}×{n} sheet: {allocations} allocations in 8 steps"
        );
    }
}
