//! A simulation step allocates nothing: counted with a global allocator,
//! on the stepping thread only (the test harness's own threads allocate at
//! times of their choosing, which once made this test fail on a loaded machine).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTED.get() {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_the_pedal_system_does_not_allocate() {
    let mut params = mrpedal::params::SystemParams::default();
    params.noise = mrpedal::params::RigNoise::typical();
    params.plant.effects = mrpedal::params::EffectSwitches::only(&mrpedal::effects::Effect::ALL);
    let scenario = mrpedal::scenario::by_name("intermittent", 0).unwrap();
    COUNTED.set(true);
    for mode in mrpedal::controller::ControllerMode::ALL {
        params.controller.mode = mode;
        let mut system = mrpedal::system::PedalSystem::new(params, 0.0).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let mut t = 0.0;
        let mut checksum = 0.0;
        for _ in 0..10_000 {
            system.set_pedal_displacement(scenario.displacement(t));
            checksum += system.outputs().pedal_force;
            system.do_step(0.001);
            t += 0.001;
        }
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert!(checksum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{mode}: {} allocations in 10 000 steps",
            after - before
        );
    }
}
