//! A control-service request (`service::vet`) from arbitrary bytes: the first bytes are the
//! request as it arrives over shared memory, the rest a script file that a `LOAD_SCRIPT` request
//! points to. Save paths point into a scratch folder, so the run never writes elsewhere.
#![no_main]
use std::io::Write;

use libfuzzer_sys::fuzz_target;
use pbd_rt_ctrl::service::{kind, vet, Availability, ControlRequest};

const REQUEST: usize = std::mem::size_of::<ControlRequest>();

fn set_path(r: &mut ControlRequest, path: &std::path::Path) {
    let b = path.as_os_str().as_encoded_bytes();
    let n = b.len().min(r.path.len());
    r.path[..n].copy_from_slice(&b[..n]);
    r.path_len = n as u64;
}

fuzz_target!(|data: &[u8]| {
    if data.len() < REQUEST + 1 {
        return;
    }
    // SAFETY: ControlRequest is repr(C) of u64, f64 and u8 fields: every bit pattern is valid.
    let mut r: ControlRequest =
        unsafe { std::ptr::read_unaligned(data.as_ptr().cast::<ControlRequest>()) };
    let flags = data[REQUEST];
    let have = Availability {
        modes: std::array::from_fn(|i| flags & (1 << (i % 8)) != 0),
        teach: flags & 0x40 != 0,
        play: flags & 0x80 != 0,
        // unknown (0) or some robot's joint count, from the byte after the flags
        n_joints: data.get(REQUEST + 1).map_or(0, |&b| usize::from(b % 33)),
    };
    let dir = std::env::temp_dir().join(format!("pbd-fuzz-control-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    match r.kind {
        kind::LOAD_SCRIPT => {
            let file = dir.join("script.toml");
            if let Ok(mut f) = std::fs::File::create(&file) {
                let _ = f.write_all(&data[REQUEST + 1..]);
            }
            set_path(&mut r, &file);
        }
        kind::SAVE_SKILL => set_path(&mut r, &dir.join("skill.json")),
        _ => {}
    }
    let _ = vet(&r, &have);
});
