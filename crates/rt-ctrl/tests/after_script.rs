//! `after_script`: the controller enters the next mode by itself on the tick after its script
//! ends, so a script-then-skill run switches on the same tick in every run (a `ctl ... mode`
//! sent when `status` reports the script done lands wherever the poller happens to be).

use pbd_rt_ctrl::config::{Config, ConfigError, Mode};
use pbd_rt_ctrl::controller::{Controller, Events};
use pbd_rt_ctrl::logger::{EventKind, ReferenceSample};
use pbd_rt_ctrl::wire::{PlantCommand, PlantState};

mod common;
use common::{counted, Counting, DT};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A script of two segments, 10 ms each (20 ticks each at 2 kHz).
const SCRIPT: &str = r#"
mode = "script"
after_script = "dmp"
[[script]]
duration = 0.01
right_pos = [0.45, -0.17, 0.97]
[[script]]
duration = 0.01
"#;

/// A `BimanualDmp` file for mode "dmp" ([`common::write_small_dmp`]).
fn dmp_file(name: &str) -> String {
    let path = std::env::temp_dir().join(format!(
        "pbd-after-script-{}-{name}.json",
        std::process::id()
    ));
    common::write_small_dmp(&path);
    path.display().to_string()
}

/// The tick (0-based) on which the controller first reports mode `dmp`, and whether any tick
/// allocated.
fn first_dmp_tick(text: &str) -> (Option<u64>, bool) {
    let cfg = Config::from_toml(text, "test").unwrap();
    let mut ctrl = Controller::new(&cfg).unwrap();
    let home = pbd_rt_ctrl::config::DEFAULT_HOME;
    let mut st = PlantState {
        q: std::array::from_fn(|i| home.get(i).copied().unwrap_or(0.0)),
        gripper_state: [1, 1],
        ..PlantState::default().for_robot(&pbd_rt_ctrl::controller::WIRE_JOINTS)
    };
    let (mut cmd, mut reference, mut events) = (
        PlantCommand::default(),
        ReferenceSample::default(),
        Events::default(),
    );
    let mut first = None;
    let mut allocated = false;
    for k in 0..80u64 {
        st.seq = k;
        st.sim_time = k as f64 * DT;
        let (_, n) = counted(|| ctrl.tick(&st, &mut cmd, &mut reference, &mut events));
        allocated |= n > 0;
        let switched = events
            .iter()
            .any(|(kind, v)| kind == EventKind::ModeChanged && v == Mode::Dmp.code() as f64);
        if reference.mode == Mode::Dmp.code() || switched {
            first.get_or_insert(k);
            assert_eq!(ctrl.mode(), Mode::Dmp, "tick {k}");
        } else {
            assert_eq!(ctrl.mode(), Mode::Script, "tick {k}");
        }
        events.clear();
    }
    (first, allocated)
}

#[test]
fn the_next_mode_enters_on_the_tick_after_the_script_ends() {
    let text = format!("{SCRIPT}[dmp]\npath = {:?}\n", dmp_file("a"));
    let (first, allocated) = first_dmp_tick(&text);
    // the script's 20 ms are complete with tick 39 (the 40th): the switch is made at its end
    // (its `ModeChanged` event), and dmp plays from tick 40
    assert_eq!(first, Some(39));
    assert!(!allocated, "a tick allocated");
    // the same tick in a second run
    assert_eq!(first_dmp_tick(&text).0, Some(39));
    // without `after_script` the script's end is held
    let held = text.replace("after_script = \"dmp\"\n", "");
    assert_eq!(first_dmp_tick(&held).0, None);
}

#[test]
fn after_script_needs_a_mode_it_can_enter() {
    let invalid = |text: &str| match Config::from_toml(text, "test") {
        Err(ConfigError::Invalid { what, reason }) => format!("{what}: {reason}"),
        other => panic!("accepted: {other:?}"),
    };
    let no_dmp = invalid(SCRIPT);
    assert!(
        no_dmp.contains("dmp.path") && no_dmp.contains("after_script \"dmp\""),
        "{no_dmp}"
    );
    let itself = invalid(&SCRIPT.replace("after_script = \"dmp\"", "after_script = \"script\""));
    assert!(itself.starts_with("after_script:"), "{itself}");
    let unknown = Config::from_toml(&SCRIPT.replace("\"dmp\"\n[[", "\"fly\"\n[["), "test");
    assert!(unknown.is_err());
}
