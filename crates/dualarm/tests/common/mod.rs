#![allow(dead_code)]
use pbd_dualarm::Model;
use std::path::PathBuf;

/// A JSON array of numbers (golden files).
pub fn arr(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn lwr() -> Model {
    Model::from_urdf_file(
        repo().join("models/bimanual_lwr4.urdf"),
        "left_tcp",
        "right_tcp",
    )
    .unwrap()
}

pub fn six() -> Model {
    Model::from_urdf_file(
        repo().join("tests/golden/two_arm6.urdf"),
        "arm_a_tcp",
        "arm_b_tcp",
    )
    .unwrap()
}

/// Small deterministic generator (xorshift) for test states.
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1)
    }
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    pub fn config(&mut self, model: &Model) -> Vec<f64> {
        model
            .joints
            .iter()
            .map(|j| {
                if j.limited {
                    self.range(j.lower, j.upper)
                } else {
                    self.range(-3.0, 3.0)
                }
            })
            .collect()
    }
    pub fn velocity(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(-scale, scale)).collect()
    }
}

/// |a - b| <= tol * max(1, |b|)
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}
