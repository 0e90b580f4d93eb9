//! `pbd-learn`: the learning-from-observation command line (`pbd-learn --help`, and `--help`
//! on each subcommand).
//!
//! ```text
//! pbd-learn observe <demo dir or files...> -o skill.json [--urdf FILE] [--basis N] [--quiet]
//! pbd-learn generate -o <dir> [--seed S] [--n N]            synthetic demos + truth.json
//! pbd-learn evaluate <skill.json> --truth <truth.json>      error at the insertion points etc.
//! pbd-learn demo [--demos DIR] [-o skill.json]              embedded demos -> skill -> evaluation
//! pbd-learn completions bash|zsh|fish|elvish|powershell
//! ```
//!
//! Without `--urdf` the embedded robot description is used, without `--demos` the embedded
//! demonstration set; outputs go where `-o` says (relative to the working directory).
//! Exit codes: 0 success, 1 failure (one line naming what and where), 2 usage error.

use clap::{Args, CommandFactory, Parser, Subcommand};
use pbd_learn::config::{load_model, ConfigSettings};
use pbd_learn::embedded;
use pbd_learn::evaluate::{evaluate, Evaluation, PoseError};
use pbd_learn::pipeline::LearnSettings;
use pbd_learn::synth::{generate, SynthSettings, TruthFile};
use pbd_learn::{learn, read_demo, read_demo_dir, Demo, LearnError, Learned, Skill, Stage};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "pbd-learn",
    version,
    about = "Learning from observation: demonstrations -> skill file",
    args_override_self = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
#[command(args_override_self = true)]
struct LearnArgs {
    /// Robot description (default: the embedded models/bimanual_lwr4.urdf).
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// RBF basis functions per DMP dimension (2..=500).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(2..=500))]
    basis: Option<u64>,
    /// No progress on stderr.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Learn a skill from demonstration files (section II of the paper).
    #[command(args_override_self = true)]
    Observe {
        /// Demonstration files or directories of `*.demo` files.
        #[arg(required = true, value_name = "DEMOS")]
        inputs: Vec<PathBuf>,
        /// The skill file to write.
        #[arg(short, long, value_name = "SKILL.json")]
        output: PathBuf,
        #[command(flatten)]
        learn: LearnArgs,
    },
    /// Generate synthetic demonstrations with their ground truth (truth.json).
    #[command(args_override_self = true)]
    Generate {
        /// The directory to write.
        #[arg(short, long, value_name = "DIR")]
        output: PathBuf,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of demonstrations (2..=50).
        #[arg(long = "n", value_name = "N", value_parser = clap::value_parser!(u64).range(2..=50))]
        n_demos: Option<u64>,
    },
    /// Score a skill file against a demo set's ground truth.
    #[command(args_override_self = true)]
    Evaluate {
        /// The skill file.
        skill: PathBuf,
        /// The `truth.json` of the demo set the skill was learned from.
        #[arg(long, value_name = "FILE")]
        truth: PathBuf,
    },
    /// Learn from the embedded demonstrations (or --demos) and score the skill.
    #[command(args_override_self = true)]
    Demo {
        /// A demo set directory with its truth.json (default: the embedded set).
        #[arg(long, value_name = "DIR")]
        demos: Option<PathBuf>,
        /// The skill file to write.
        #[arg(short, long, value_name = "SKILL.json", default_value = "skill.json")]
        output: PathBuf,
        #[command(flatten)]
        learn: LearnArgs,
    },
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// Progress on stderr: an `indicatif` bar per stage on a terminal (redrawn in place), one line
/// per finished stage otherwise (logs, CI).
struct Progress {
    quiet: bool,
    current: Option<(Stage, indicatif::ProgressBar)>,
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
        if self.current.as_ref().map(|(s, _)| *s) != Some(stage) {
            if let Some((_, bar)) = self.current.take() {
                bar.finish();
            }
            let bar = indicatif::ProgressBar::new(total as u64).with_style(
                indicatif::ProgressStyle::with_template(
                    "{msg:<48} [{bar:30}] {pos}/{len}  {elapsed_precise}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("#>."),
            );
            bar.set_message(stage.name());
            self.current = Some((stage, bar));
        }
        if let Some((_, bar)) = &self.current {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
    }
    fn finish(&mut self) {
        if let Some((_, bar)) = self.current.take() {
            bar.finish();
        }
    }
}

fn load_demos(inputs: &[PathBuf]) -> Result<Vec<Demo>, LearnError> {
    let mut demos = Vec::new();
    for p in inputs {
        if p.is_dir() {
            demos.extend(read_demo_dir(p)?);
        } else {
            demos.push(read_demo(p)?);
        }
    }
    Ok(demos)
}

fn run_observe(demos: &[Demo], out: &Path, a: &LearnArgs) -> Result<(Learned, f64), LearnError> {
    let t0 = Instant::now();
    let (model, urdf_name) = match &a.urdf {
        Some(p) => (load_model(p)?, p.display().to_string()),
        None => (
            embedded::default_model()?,
            embedded::DEFAULT_URDF_NAME.to_string(),
        ),
    };
    let quiet = a.quiet;
    for w in &model.warnings {
        eprintln!("pbd-learn: {urdf_name}: warning: {w}");
    }
    let mut settings = LearnSettings::default();
    if let Some(n) = a.basis {
        settings = settings.with_basis(n as usize);
    }
    let config = ConfigSettings::default();
    let mut progress = Progress {
        quiet,
        current: None,
        start: Instant::now(),
        tty: std::io::stderr().is_terminal(),
    };
    let learned = learn(
        demos,
        &settings,
        &config,
        &model,
        &urdf_name,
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

fn main_inner(cli: &Cli) -> Result<(), LearnError> {
    match &cli.command {
        Command::Observe {
            inputs,
            output,
            learn,
        } => {
            let demos = load_demos(inputs)?;
            let (learned, wall) = run_observe(&demos, output, learn)?;
            summary(&learned, output, wall);
        }
        Command::Generate {
            output,
            seed,
            n_demos,
        } => {
            let mut s = SynthSettings::default();
            if let Some(n) = n_demos {
                s.n_demos = *n as usize;
            }
            let set = generate(*seed, &s);
            set.save(output, &s)?;
            println!(
                "{} demonstrations (seed {seed}) and truth.json written to {}",
                s.n_demos,
                output.display()
            );
        }
        Command::Evaluate { skill, truth } => {
            let skill = Skill::load(skill)?;
            let truth = TruthFile::load(truth)?;
            print_evaluation(&evaluate(&skill, &truth)?);
        }
        Command::Demo {
            demos,
            output,
            learn,
        } => {
            let (set, truth) = match demos {
                Some(dir) => {
                    println!("demonstrations: {}", dir.display());
                    (
                        read_demo_dir(dir)?,
                        TruthFile::load(&dir.join("truth.json"))?,
                    )
                }
                None => {
                    println!("demonstrations: the embedded set (data/demos)");
                    (embedded::demos()?, embedded::truth()?)
                }
            };
            let (learned, wall) = run_observe(&set, output, learn)?;
            summary(&learned, output, wall);
            print_evaluation(&evaluate(&learned.skill, &truth)?);
            println!("\nplayback in the simulation through pbd-ctrl: examples/demo_skill.py (part of `make demo`)");
        }
        Command::Completions { shell } => {
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "pbd-learn",
                &mut std::io::stdout(),
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match main_inner(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pbd-learn: {e}");
            ExitCode::FAILURE
        }
    }
}
