//! The controller's tick allocates nothing: `Controller::tick` in every mode (including the
//! Cartesian impedance law and a script with segment switches, safe hold entry and recovery),
//! the log sink, the histograms, plus the transport's receive and send. Counted per thread
//! (the logger thread allocates freely while it writes the file). The only allocation allowed
//! is iceoryx2 0.10's one 48-byte `Arc` per published sample (`Publisher::loan_uninit`), pinned
//! in `tests/no_alloc.rs` too.

use core::time::Duration;

use pbd_rt_ctrl::config::{Config, Mode};
use pbd_rt_ctrl::controller::{Controller, Events};
use pbd_rt_ctrl::ipc::{IceoryxPlant, IpcSettings, PlantPort};
use pbd_rt_ctrl::logger::{EventSample, Logger, Record, ReferenceSample};
use pbd_rt_ctrl::plant::Plant;
use pbd_rt_ctrl::stats::Histogram;
use pbd_rt_ctrl::wire::{PlantCommand, PlantState, MAX_JOINTS};

mod common;
use common::{counted, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

const SCRIPT: &str = r#"
mode = "script"
[payload]
left_mass = 0.15
left_com = [0.04, 0.0, 0.0]
[[script]]
duration = 0.05
right_pos = [0.45, -0.17, 0.97]
gripper = [1, 1]
[[script]]
duration = 0.05
left_pos = [0.46, 0.15, 0.94]
left_quat = [0.0, 0.7071068, 0.7071068, 0.0]
posture = [0.0, -0.7, -0.6, 0.3, 1.7, -0.3, -0.8, -1.8, 0.7, -0.6, -0.3, 1.7, 0.3, -0.7, 1.7]
k_pos = 800.0
payload_mass = [0.27, 0.0]
"#;

#[test]
fn controller_tick_and_loop_pieces_do_not_allocate() {
    let dir = std::env::temp_dir().join(format!("pbd-noalloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dmp_path = dir.join("skill.json");
    common::write_small_dmp(&dmp_path);
    let text = format!(
        "{SCRIPT}\n[dmp]\npath = {:?}\n",
        dmp_path.display().to_string()
    );
    let cfg = Config::from_toml(&text, "test").unwrap();
    let mut ctrl = Controller::new(&cfg).unwrap();
    let (mut sink, logger) = Logger::start(&dir.join("t.mcap"), 1 << 14, None).unwrap();
    let mut hist = Histogram::new();
    let mut events = Events::default();
    let prefix = format!("pbd-rust-test/{}-noalloc-ctrl", std::process::id());
    let mut plant = IceoryxPlant::connect(&IpcSettings::default().prefix(&prefix)).unwrap();
    let mut port =
        PlantPort::connect(&IpcSettings::default().prefix(&prefix).node_name("p")).unwrap();
    let home = pbd_rt_ctrl::config::DEFAULT_HOME;
    let q0: [f64; MAX_JOINTS] = std::array::from_fn(|i| home.get(i).copied().unwrap_or(0.0));
    let mut st = PlantState {
        q: q0,
        gripper_state: [1, 1],
        ..PlantState::default().for_robot(&pbd_rt_ctrl::controller::WIRE_JOINTS)
    };
    let mut got = PlantState::default();
    let mut cmd = PlantCommand::default();
    let mut got_cmd = PlantCommand::default();
    let mut reference = ReferenceSample::default();
    let mut k = 0u64;
    let mut tick = |ctrl: &mut Controller, st: &mut PlantState, corrupt: bool| -> (usize, usize) {
        st.seq = if corrupt { k + 100 } else { k };
        st.sim_time = k as f64 * 5e-4;
        k = st.seq + 1;
        port.publish_state(st).unwrap();
        let (_, a_loop) = counted(|| {
            assert!(plant.recv_state(&mut got, Duration::from_secs(1)).unwrap());
            ctrl.tick(&got, &mut cmd, &mut reference, &mut events);
            sink.log(Record::State(got));
            sink.log(Record::Command(cmd, got.sim_time));
            sink.log(Record::Reference(reference));
            for (kind, value) in events.iter() {
                sink.log(Record::Event(EventSample {
                    seq: got.seq,
                    sim_time: got.sim_time,
                    kind,
                    value,
                }));
            }
            events.clear();
            hist.record(1234);
            let _ = hist.summary();
        });
        let (_, a_send) = counted(|| plant.send_command(&cmd).unwrap());
        assert!(port
            .recv_command(&mut got_cmd, Duration::from_secs(1))
            .unwrap());
        assert_eq!(got_cmd.seq, got.seq);
        (a_loop, a_send)
    };
    for _ in 0..50 {
        tick(&mut ctrl, &mut st, false); // warm-up (first connection of the ports)
    }
    let mut total_loop = 0;
    let mut total_send = 0;
    let mut n = 0;
    for m in [
        Mode::Hold,
        Mode::Joint,
        Mode::Cartesian,
        Mode::Script,
        Mode::Dmp,
        Mode::Zero,
    ] {
        let mut ev = Events::default();
        assert!(ctrl.set_mode(m, &mut ev));
        for i in 0..300 {
            // a small motion so every branch computes real numbers
            st.q[3] = q0[3] + 0.01 * (i as f64 * 0.01).sin();
            st.qdot[3] = 0.01;
            let (a, s) = tick(&mut ctrl, &mut st, m == Mode::Cartesian && i == 100);
            total_loop += a;
            total_send += s;
            n += 1;
        }
    }
    // NaN state: safe hold path
    st.q[5] = f64::NAN;
    let (a, s) = tick(&mut ctrl, &mut st, false);
    total_loop += a;
    total_send += s;
    n += 1;
    assert!(ctrl.in_safe_hold());
    eprintln!("allocations over {n} ticks: loop {total_loop}, iceoryx2 send {total_send}");
    assert_eq!(total_loop, 0, "the controller tick allocates");
    assert!(
        total_send <= n,
        "send allocates more than iceoryx2's one Arc per sample"
    );
    drop(sink);
    let summary = logger.finish().unwrap();
    assert_eq!(summary.dropped, 0);
    std::fs::remove_dir_all(&dir).ok();
}
