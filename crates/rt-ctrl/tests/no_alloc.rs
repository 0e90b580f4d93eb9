//! Allocations on the tick, counted by a global allocator around steady-state ticks of the
//! controller side (receive state, send command) and of the Rust plant stand-in.
//!
//! Our code allocates nothing per tick. iceoryx2 0.10 itself allocates one small `Arc`
//! (48 bytes) per published sample inside `Publisher::loan_uninit` (`ChunkMutSharedState::new`);
//! the receive paths and the event notify/wait allocate nothing. The test pins exactly that, so
//! any further allocation (ours or a regression upstream) fails it.

use core::time::Duration;

use pbd_rt_ctrl::ipc::{IceoryxPlant, IpcSettings, PlantPort, WaitMode};
use pbd_rt_ctrl::plant::Plant;
use pbd_rt_ctrl::wire::{PlantCommand, PlantState};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;
use counting_alloc::{counted, so_far};

fn ticks(wait: WaitMode, tag: &str) {
    let prefix = format!("pbd-rust-test/{}-noalloc-{tag}", std::process::id());
    let mut ctrl =
        IceoryxPlant::connect(&IpcSettings::default().prefix(&prefix).wait(wait)).unwrap();
    let mut port = PlantPort::connect(
        &IpcSettings::default()
            .prefix(&prefix)
            .node_name("p")
            .wait(wait),
    )
    .unwrap();
    let mut st = PlantState::default();
    let mut got = PlantState::default();
    let mut cmd = PlantCommand::default();
    let mut got_cmd = PlantCommand::default();
    let mut per_op = [0usize; 4];
    let mut tick = |k: u64, st: &mut PlantState| {
        let a0 = so_far();
        st.seq = k;
        port.publish_state(st).unwrap();
        let a1 = so_far();
        assert!(ctrl.recv_state(&mut got, Duration::from_secs(1)).unwrap());
        let a2 = so_far();
        cmd.seq = got.seq;
        ctrl.send_command(&cmd).unwrap();
        let a3 = so_far();
        assert!(port
            .recv_command(&mut got_cmd, Duration::from_secs(1))
            .unwrap());
        let a4 = so_far();
        per_op[0] += a1 - a0;
        per_op[1] += a2 - a1;
        per_op[2] += a3 - a2;
        per_op[3] += a4 - a3;
        assert_eq!(got_cmd.seq, k);
    };
    for k in 0..100 {
        tick(k, &mut st); // warm-up: connections are established on first use
    }
    counted(|| {
        for k in 100..1100 {
            tick(k, &mut st);
        }
    });
    eprintln!("{tag}: allocations per op over 1000 ticks [publish_state, recv_state, send_command, recv_command] = {per_op:?}");
    let n = 1000;
    assert_eq!(per_op[1], 0, "{tag}: recv_state allocates");
    assert_eq!(per_op[3], 0, "{tag}: recv_command allocates");
    // at most one Arc per published sample, inside iceoryx2's loan
    assert!(
        per_op[0] <= n,
        "{tag}: publish_state allocates more than iceoryx2's loan"
    );
    assert!(
        per_op[2] <= n,
        "{tag}: send_command allocates more than iceoryx2's loan"
    );
    assert_eq!(so_far(), per_op.iter().sum::<usize>());
}

// one test function: the allocation counter is process-global
#[test]
fn steady_state_ticks_do_not_allocate() {
    ticks(WaitMode::Event, "event");
    ticks(WaitMode::Spin, "spin");
}
