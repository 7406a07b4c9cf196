//! `Controller::step` allocates nothing: a counting global allocator, armed only around
//! the `step()` calls, over a whole closed-loop mission with both laws.
//! (A test binary of its own: the allocator is global to the binary.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use controller::{Controller, LawKind, Sensors};
use sim_core::closed_loop::fly;
use sim_core::endpoint::{Endpoint, Reply};
use sim_core::error::LinkError;
use sim_core::scenario::Scenario;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The controller, with the allocator armed only inside `step()`.
struct Armed(Controller<f64>, usize);

impl Endpoint for Armed {
    fn exchange(&mut self, _k: u64, sensors: &Sensors<f64>) -> Result<Reply, LinkError> {
        ARMED.with(|a| a.set(true));
        let output = self.0.step(sensors);
        ARMED.with(|a| a.set(false));
        self.1 += 1;
        Ok(Reply {
            output,
            telemetry: *self.0.telemetry(),
        })
    }

    fn take_events(&mut self, log: &mut sim_core::endpoint::EventLog) {
        while let Some(e) = self.0.pop_event() {
            log.push(e);
        }
    }
}

#[test]
fn step_allocates_nothing_over_a_whole_mission() {
    // The counter works: an allocation while armed is seen.
    ARMED.with(|a| a.set(true));
    let probe = vec![1u8; 16];
    ARMED.with(|a| a.set(false));
    assert_eq!(ALLOCATIONS.swap(0, Ordering::SeqCst), 1);
    drop(probe);

    for law in [LawKind::Ppc, LawKind::Pd] {
        let mut scenario = Scenario::default();
        scenario.controller.law = law;
        let mut ep = Armed(Controller::new(scenario.controller).unwrap(), 0);
        let record = fly(&scenario, &mut ep, |_, _| {}).unwrap();
        assert_eq!(ep.1, 25_001);
        assert!(record.rows.last().unwrap().enabled());
        assert_eq!(
            ALLOCATIONS.load(Ordering::SeqCst),
            0,
            "{law:?}: step() allocated"
        );
    }
}
