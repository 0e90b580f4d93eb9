//! `pbd-learn`: the learning-from-observation command line.
//!
//! ```text
//! pbd-learn observe <demo dir or files...> -o skill.json [--urdf models/bimanual_lwr4.urdf] [--basis N] [--quiet]
//! pbd-learn generate -o <dir> [--seed S] [--n N]          synthetic demos + truth.json
//! pbd-learn evaluate <skill.json> --truth <truth.json>    error at the insertion points etc.
//! pbd-learn demo [--demos data/demos] [-o out/skill.json] embedded demos -> skill -> evaluation
//! ```

use pbd_learn::config::{default_urdf, load_model, ConfigSettings};
use pbd_learn::evaluate::{evaluate, Evaluation, PoseError};
use pbd_learn::pipeline::LearnSettings;
use pbd_learn::synth::{generate, SynthSettings, TruthFile};
use pbd_learn::{learn, read_demo, read_demo_dir, Demo, LearnError, Learned, Skill, Stage};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage:
  pbd-learn observe <demo dir | .demo files...> -o <skill.json> [--urdf <file>] [--basis <n>] [--quiet]
  pbd-learn generate -o <dir> [--seed <s>] [--n <demos>]
  pbd-learn evaluate <skill.json> --truth <truth.json>
  pbd-learn demo [--demos <dir>] [-o <skill.json>]";

struct Args {
    positional: Vec<String>,
    options: Vec<(String, String)>,
    flags: Vec<String>,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut a = Args {
        positional: vec![],
        options: vec![],
        flags: vec![],
    };
    let mut i = 0;
    while i < args.len() {
        let s = &args[i];
        match s.as_str() {
            "--quiet" | "-q" | "--help" | "-h" => a.flags.push(s.clone()),
            _ if s.starts_with('-') => {
                let v = args.get(i + 1).ok_or(format!("{s} needs a value"))?;
                a.options.push((s.clone(), v.clone()));
                i += 1;
            }
            _ => a.positional.push(s.clone()),
        }
        i += 1;
    }
    Ok(a)
}

impl Args {
    fn get(&self, names: &[&str]) -> Option<&str> {
        self.options
            .iter()
            .rev()
            .find(|(k, _)| names.contains(&k.as_str()))
            .map(|(_, v)| v.as_str())
    }
    fn flag(&self, names: &[&str]) -> bool {
        self.flags.iter().any(|f| names.contains(&f.as_str()))
    }
}

fn repo_path(rel: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::canonicalize(&root).unwrap_or(root).join(rel)
}

/// Progress on stderr: redrawn bars on a terminal, one line per finished stage otherwise.
struct Progress {
    quiet: bool,
    current: Option<Stage>,
    start: Instant,
    tty: bool,
}

impl Progress {
    fn update(&mut self, stage: Stage, done: usize, total: usize) {
        if self.quiet {
            return;
        }
        if !self.tty {
            if done == total && total > 0 {
                eprintln!(
                    "{:<48} done  {:5.2}s",
                    stage.name(),
                    self.start.elapsed().as_secs_f64()
                );
            }
            return;
        }
        if self.current != Some(stage) {
            if self.current.is_some() {
                eprintln!();
            }
            self.current = Some(stage);
        }
        let width = 30;
        let filled = (done * width)
            .checked_div(total)
            .unwrap_or(width)
            .min(width);
        eprint!(
            "\r{:<48} [{}{}] {done}/{total}  {:5.2}s",
            stage.name(),
            "#".repeat(filled),
            ".".repeat(width - filled),
            self.start.elapsed().as_secs_f64()
        );
        let _ = std::io::stderr().flush();
    }
    fn finish(&mut self) {
        if !self.quiet && self.tty && self.current.is_some() {
            eprintln!();
        }
    }
}

fn load_demos(inputs: &[String]) -> Result<Vec<Demo>, LearnError> {
    let mut demos = Vec::new();
    for i in inputs {
        let p = Path::new(i);
        if p.is_dir() {
            demos.extend(read_demo_dir(p)?);
        } else {
            demos.push(read_demo(p)?);
        }
    }
    Ok(demos)
}

fn run_observe(
    inputs: &[String],
    out: &Path,
    urdf: &Path,
    basis: Option<usize>,
    quiet: bool,
) -> Result<(Learned, f64), LearnError> {
    let t0 = Instant::now();
    let demos = load_demos(inputs)?;
    let model = load_model(urdf)?;
    let mut settings = LearnSettings::default();
    if let Some(n) = basis {
        settings = settings.with_basis(n);
    }
    let config = ConfigSettings::default();
    let mut progress = Progress {
        quiet,
        current: None,
        start: Instant::now(),
        tty: std::io::stderr().is_terminal(),
    };
    let learned = learn(
        &demos,
        &settings,
        &config,
        &model,
        &urdf.display().to_string(),
        &mut |s, d, n| progress.update(s, d, n),
    )?;
    progress.finish();
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| LearnError::Io {
                path: dir.display().to_string(),
                message: e.to_string(),
            })?;
        }
    }
    learned.skill.save(out)?;
    Ok((learned, t0.elapsed().as_secs_f64()))
}

fn summary(learned: &Learned, out: &Path, wall: f64) {
    let s = &learned.skill;
    println!("\nskill written to {}", out.display());
    println!(
        "\n{:<10} {:>8} {:>9} {:>9} {:>12}",
        "demo", "samples", "duration", "outliers", "DTW cost"
    );
    for d in &s.provenance.demos {
        let name = Path::new(&d.name)
            .file_stem()
            .map_or(d.name.clone(), |s| s.to_string_lossy().into_owned());
        println!(
            "{:<10} {:>8} {:>8.2}s {:>9} {:>12.1}",
            name, d.samples, d.duration_s, d.outliers, d.alignment_cost
        );
    }
    println!(
        "\n{:<22} {:>9} {:>9} {:>9} {:>9}",
        "segment", "t start", "t end", "x start", "x end"
    );
    for g in &s.segments {
        println!(
            "{:<22} {:>8.2}s {:>8.2}s {:>9.3} {:>9.3}",
            g.label, g.t_start, g.t_end, g.x_start, g.x_end
        );
    }
    let ic = &s.initial_configuration;
    let sp_a = s
        .spread
        .p_a
        .iter()
        .map(|v| v.iter().cloned().fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let sp_r = s
        .spread
        .p_r
        .iter()
        .map(|v| v.iter().cloned().fold(0.0, f64::max))
        .fold(0.0, f64::max);
    println!(
        "\n{:<44} {:>12} {:>12}",
        "initial configuration", "optimised", "naive"
    );
    println!(
        "{:<44} {:>11.1}° {:>11.1}°",
        "min joint-limit margin over the task",
        ic.min_limit_margin_deg,
        ic.naive.min_limit_margin_deg
    );
    println!(
        "{:<44} {:>12} {:>12}",
        "tightest joint", ic.tightest_joint, ic.naive.tightest_joint
    );
    println!(
        "{:<44} {:>12.4} {:>12.4}",
        format!(
            "min manipulability (threshold {})",
            ic.manipulability_threshold
        ),
        ic.min_manipulability,
        ic.naive.min_manipulability
    );
    let deg = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.1}°"));
    println!(
        "{:<44} {:>12} {:>12}",
        "closest approach to a joint-axis alignment",
        deg(ic.min_alignment_margin_deg),
        deg(ic.naive.min_alignment_margin_deg)
    );
    println!(
        "{:<44} {:>10.1}mm {:>10.1}mm",
        "max TCP tracking error",
        1e3 * ic.max_position_error,
        1e3 * ic.naive.max_position_error
    );
    println!(
        "{:<44} {:>11.2}° {:>11.2}°",
        "torso angle",
        ic.q[0].to_degrees(),
        ic.naive.q0[0].to_degrees()
    );
    println!("\nDMP: tau {:.2} s, {} basis functions per dimension; max spread p_a {:.1} mm, p_r {:.1} mm", s.dmp.tau(), s.dmp.settings().n_basis, 1e3 * sp_a, 1e3 * sp_r);
    let stages: Vec<String> = learned
        .timings
        .iter()
        .map(|(st, t)| format!("{} {:.2}s", st.name().split(' ').next().unwrap_or(""), t))
        .collect();
    println!("run time {wall:.2} s ({})", stages.join(", "));
}

fn print_pose_error(name: &str, e: &Option<PoseError>) {
    match e {
        Some(e) => println!(
            "{:<20} {:>8.1}mm {:>8.1}° {:>8.1}mm {:>8.1}°",
            name,
            1e3 * e.absolute_position,
            e.absolute_orientation_deg,
            1e3 * e.relative_position,
            e.relative_orientation_deg
        ),
        None => println!("{name:<20} (segment not found)"),
    }
}

fn print_evaluation(e: &Evaluation) {
    println!("\nerror of the learned skill against ground truth (DMP played at nominal speed)");
    println!(
        "{:<20} {:>10} {:>9} {:>10} {:>9}",
        "insertion point", "abs pos", "abs ori", "rel pos", "rel ori"
    );
    print_pose_error("relative insertion", &e.insertion.relative_insertion);
    print_pose_error("absolute insertion", &e.insertion.absolute_insertion);
    println!(
        "segmentation: mean boundary error {:.3} s; labels {}",
        e.segmentation_error_s,
        if e.labels_match {
            "match the task"
        } else {
            "differ from the task"
        }
    );
    println!("(orientations come from a 4-dof human arm model and are approximate: refinement corrects them)");
}

fn main_inner(argv: &[String]) -> Result<(), String> {
    let Some(cmd) = argv.first() else {
        return Err(USAGE.into());
    };
    let a = parse(&argv[1..])?;
    if a.flag(&["--help", "-h"]) {
        println!("{USAGE}");
        return Ok(());
    }
    let err = |e: LearnError| e.to_string();
    let urdf = a
        .get(&["--urdf"])
        .map(PathBuf::from)
        .unwrap_or_else(default_urdf);
    let basis = match a.get(&["--basis"]) {
        Some(b) => Some(
            b.parse::<usize>()
                .map_err(|_| format!("--basis: `{b}` is not a count"))?,
        ),
        None => None,
    };
    match cmd.as_str() {
        "observe" => {
            if a.positional.is_empty() {
                return Err(USAGE.into());
            }
            let out = PathBuf::from(a.get(&["-o", "--output"]).unwrap_or("skill.json"));
            let (learned, wall) = run_observe(
                &a.positional,
                &out,
                &urdf,
                basis,
                a.flag(&["--quiet", "-q"]),
            )
            .map_err(err)?;
            summary(&learned, &out, wall);
            Ok(())
        }
        "generate" => {
            let out = PathBuf::from(
                a.get(&["-o", "--output"])
                    .ok_or("generate needs -o <dir>")?,
            );
            let seed: u64 = a
                .get(&["--seed"])
                .unwrap_or("1")
                .parse()
                .map_err(|_| "--seed must be an integer")?;
            let mut s = SynthSettings::default();
            if let Some(n) = a.get(&["--n"]) {
                s.n_demos = n.parse().map_err(|_| "--n must be an integer")?;
            }
            let set = generate(seed, &s);
            set.save(&out, &s).map_err(err)?;
            println!(
                "{} demonstrations (seed {seed}) and truth.json written to {}",
                s.n_demos,
                out.display()
            );
            Ok(())
        }
        "evaluate" => {
            let skill = a.positional.first().ok_or(USAGE)?;
            let truth = a
                .get(&["--truth"])
                .ok_or("evaluate needs --truth <truth.json>")?;
            let skill = Skill::load(Path::new(skill)).map_err(err)?;
            let truth = TruthFile::load(Path::new(truth)).map_err(err)?;
            print_evaluation(&evaluate(&skill, &truth).map_err(err)?);
            Ok(())
        }
        "demo" => {
            let dir = a
                .get(&["--demos"])
                .map(PathBuf::from)
                .unwrap_or_else(|| repo_path("data/demos"));
            let out = a
                .get(&["-o", "--output"])
                .map(PathBuf::from)
                .unwrap_or_else(|| repo_path("out/skill.json"));
            println!("embedded demonstrations: {}", dir.display());
            let (learned, wall) = run_observe(
                &[dir.display().to_string()],
                &out,
                &urdf,
                basis,
                a.flag(&["--quiet", "-q"]),
            )
            .map_err(err)?;
            summary(&learned, &out, wall);
            let truth = TruthFile::load(&dir.join("truth.json")).map_err(err)?;
            print_evaluation(&evaluate(&learned.skill, &truth).map_err(err)?);
            println!("\nplayback in the simulation through pbd-ctrl: examples/demo_skill.py (part of `make demo`)");
            Ok(())
        }
        "--help" | "-h" | "help" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(format!("unknown command `{other}`\n{USAGE}")),
    }
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    match main_inner(&argv) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pbd-learn: {e}");
            ExitCode::from(2)
        }
    }
}
