//! A time step allocates nothing once its buffers have grown (the hot path
//! of issue 3): a counting allocator wraps the system one in this test
//! binary and counts the calls during steps after the first few.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use talus::integrator::Integrator;
use talus::simulation::Simulation;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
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
static GLOBAL: Counting = Counting;

mod common;

/// 2D and 3D, with the reordering (every 10 steps) inside the window.
/// The 2D run allocates nothing; the 3D column is still spreading, so its
/// buffers (the cell list's occupied block, the list of stretched particles)
/// still grow now and then (measured: 4 times in 40 steps), but never once
/// per step.
#[test]
fn steps_allocate_nothing_once_warm() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = common::simulation::<2>(common::bui2008(&["resolution.dx=0.01"]));
        let mut integrator = Integrator::new(&sim);
        assert_eq!(
            count_after_warm_up(&mut sim, &mut integrator),
            0,
            "2D: allocations in 40 steps"
        );
        let case = common::case(
            common::COLUMN_2D,
            &["dimension=3", "column.width=0.02", "domain.width=0.02"],
        );
        let mut sim = common::simulation::<3>(case);
        let mut integrator = Integrator::new(&sim);
        let n = count_after_warm_up(&mut sim, &mut integrator);
        assert!(n < 10, "3D: {n} allocations in 40 steps");
    });
}

/// Allocations during 40 steps after 30 steps of warm-up.
fn count_after_warm_up<const D: usize>(
    sim: &mut Simulation<D>,
    integrator: &mut Integrator<D>,
) -> usize {
    for _ in 0..30 {
        integrator.step(sim).unwrap();
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..40 {
        integrator.step(sim).unwrap();
    }
    ALLOCATIONS.load(Ordering::Relaxed) - before
}
