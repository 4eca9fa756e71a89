//! The `mimesis` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::drama::kernel::DramaParams;

/// Mimesis: learning motor skills by imitation (Billard & Matarić 2000).
#[derive(Parser, Debug)]
#[command(name = "mimesis", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the interactive lab (the default command).
    Lab {
        /// Scene file (or a name in scenes/); default: scenes/sequence1.ron.
        scene: Option<String>,
        /// Render, write a PNG screenshot of the window to FILE and exit.
        #[arg(long, value_name = "FILE")]
        screenshot: Option<PathBuf>,
        /// Frames to render before the screenshot.
        #[arg(long, default_value_t = 60)]
        frames: u32,
        /// Replay a saved session in the window (its scene and commands, on their ticks).
        #[arg(long, value_name = "FILE", conflicts_with = "scene")]
        session: Option<PathBuf>,
    },
    /// Run the DRAMA network alone on a time series (CSV in, CSV out).
    Drama(DramaArgs),
    /// Run a scene headless: observe, reproduce, measure; write metrics, traces and figures.
    Run {
        /// Scene file (or a name in scenes/).
        #[arg(required_unless_present = "session")]
        scene: Option<String>,
        /// Replay a session saved in the lab instead (its scene is embedded): the metrics are the
        /// lesson's grade.
        #[arg(long, value_name = "FILE", conflicts_with_all = ["scene", "set", "save", "load"])]
        session: Option<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a parameter: name=value (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Print simulated and wall seconds and their ratio.
        #[arg(long)]
        timing: bool,
        /// Save the learned networks to FILE when observation ends.
        #[arg(long, value_name = "FILE")]
        save: Option<PathBuf>,
        /// Skip observing: reproduce from the networks saved in FILE.
        #[arg(long, value_name = "FILE")]
        load: Option<PathBuf>,
        /// With --load: keep the scene's observe phases, so the loaded network learns more skills (and
        /// --save writes it grown).
        #[arg(long, requires = "load")]
        learn: bool,
        /// Frames per second of demonstration.bvh and reproduction.bvh in --out (default 100, the
        /// simulation's tick; 1 to 1000).
        #[arg(long, value_name = "FPS", requires = "out")]
        bvh_fps: Option<f64>,
    },
    /// Run scenes over a grid of ε, observation noise and any parameter, several seeds each, on every
    /// core; print a Markdown table of means ± standard deviations.
    Sweep {
        /// The scene (or give several with --scenes).
        #[arg(required_unless_present_any = ["scenes", "merge"])]
        scene: Option<String>,
        /// More scenes, comma-separated (each a row group of the table).
        #[arg(long, value_delimiter = ',')]
        scenes: Vec<String>,
        /// A further axis of the grid: NAME=v1,v2,… for any parameter (repeatable).
        #[arg(long = "grid", value_name = "NAME=V1,V2,…")]
        grid: Vec<String>,
        /// Runs at once (default: every core); the table is the same for any number.
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Run only the I-th of N deterministic slices of the grid (for a cluster; see --merge).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Write each run's measures to FILE, one JSON object per line.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Print the table of the whole sweep from the --json files of its shards (runs nothing).
        #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with_all = ["scene", "scenes", "shard", "json"])]
        merge: Vec<PathBuf>,
        /// Values of ε, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [0.02, 0.05, 0.1, 0.2])]
        epsilon: Vec<f64>,
        /// Observation noise σ in metres, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.001, 0.003])]
        noise: Vec<f64>,
        /// Seeds, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 3])]
        seeds: Vec<u64>,
        /// Other parameter overrides: name=value (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Check a scene without running it.
    Check { scene: String },
    /// The adaptive-window experiment: a DRAMA chain learning jittered onsets, replayed with every
    /// fixed ε of the grid and with adaptive windows; prints the Markdown table.
    Epsilon {
        /// Sequences averaged per cell.
        #[arg(long, default_value_t = 40)]
        sequences: u64,
        /// Cerebellar decay per tick (the setting: 0.99; the model's default: 0.94).
        #[arg(long, default_value_t = 0.99)]
        decay: f64,
    },
    /// Write the largest network the bounds allow to FILE (for testing saves).
    #[command(hide = true)]
    SaveLargest { file: PathBuf },
    /// Read a motion recording (BVH, DeepMimic clip, keypoint CSV, OpenPose folder); report its joints,
    /// frames and mapping onto the avatar; optionally write a scene that demonstrates it.
    Import {
        file: PathBuf,
        /// Write a scene demonstrating the recording.
        #[arg(long, value_name = "SCENE.ron")]
        scene_out: Option<PathBuf>,
        /// Frame rate of an OpenPose folder.
        #[arg(long)]
        fps: Option<f64>,
        /// The plane a 2D track was seen in (or to project a 3D one onto): frontal, sagittal, sagittal-left.
        #[arg(long, default_value = "frontal")]
        plane: String,
        /// Write the upper body of a 3D recording, projected on the plane, as a keypoint CSV.
        #[arg(long, value_name = "CSV")]
        keypoints_out: Option<PathBuf>,
        /// Draw the avatar in six of the recording's postures (PNG).
        #[arg(long, value_name = "PNG")]
        snapshots: Option<PathBuf>,
    },
    /// Print the avatar's joints (name, parent, DOF, axes, limits, length, mass).
    Skeleton {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args, Debug)]
pub struct DramaArgs {
    /// Input series: a header, then rows `gate,x0,x1,…` (gate 1 or 0).
    #[arg(long, value_name = "IN.csv")]
    pub input: PathBuf,
    /// Output activities: `t,y0,y1,…`, one row per step.
    #[arg(long, value_name = "TRACE.csv")]
    pub trace: PathBuf,
    /// Output learned connections: `from,to,tau,weight`.
    #[arg(long, value_name = "CONN.csv")]
    pub connections: PathBuf,
    /// Self-decay τ_ii of every unit.
    #[arg(long, default_value_t = 0.95)]
    pub decay: f64,
    /// ε: relative width of the temporal window.
    #[arg(long, default_value_t = 0.1)]
    pub epsilon: f64,
    /// θ: divisor of the weight threshold.
    #[arg(long, default_value_t = 2.0)]
    pub theta: f64,
    /// a: confidence increment.
    #[arg(long, default_value_t = 1.0)]
    pub increment: f64,
    /// Activities below this become 0.
    #[arg(long, default_value_t = 0.01)]
    pub floor: f64,
}

/// Parse the command line and run it.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Drama(a)) => {
            let params = DramaParams {
                epsilon: a.epsilon,
                theta: a.theta,
                increment: a.increment,
                floor: a.floor,
                decay: a.decay,
                adaptive: false,
            };
            report(crate::drama::cli::drama_command(
                &a.input,
                &a.trace,
                &a.connections,
                params,
            ))
        }
        Some(Command::Run {
            scene,
            session,
            out,
            set,
            timing,
            save,
            load,
            learn,
            bvh_fps,
        }) => {
            if let Some(Err(e)) = bvh_fps.map(crate::experiment::motion_out::check_bvh_fps) {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
            if save.is_some() && load.is_some() && !learn {
                eprintln!(
                    "error: --save with --load needs --learn (a loaded network learns only with --learn)"
                );
                return ExitCode::FAILURE;
            }
            if let Some(file) = session {
                return report(crate::control::session::run_session(
                    &file,
                    out.as_deref(),
                    timing,
                    bvh_fps,
                ));
            }
            let path = crate::scene::resolve(&scene.unwrap_or_default());
            let options = crate::experiment::run::RunOptions {
                out,
                set,
                timing,
                progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
                save,
                load,
                learn,
                bvh_fps,
            };
            report(crate::experiment::run::run_command(&path, &options))
        }
        Some(Command::Sweep {
            scene,
            scenes,
            grid,
            jobs,
            shard,
            json,
            merge,
            epsilon,
            noise,
            seeds,
            set,
        }) => {
            use crate::experiment::sweep;
            if !merge.is_empty() {
                return report(sweep::merge_command(&merge));
            }
            let spec = (|| -> Result<sweep::SweepSpec, String> {
                Ok(sweep::SweepSpec {
                    scenes: scene
                        .iter()
                        .chain(&scenes)
                        .map(|s| crate::scene::resolve(s))
                        .collect(),
                    epsilons: epsilon,
                    noises: noise,
                    grid: grid
                        .iter()
                        .map(|g| sweep::parse_grid(g))
                        .collect::<Result<_, _>>()?,
                    seeds,
                    set,
                    jobs,
                    shard: shard.as_deref().map(sweep::parse_shard).transpose()?,
                    json,
                })
            })();
            report(spec.and_then(|spec| sweep::sweep_command(&spec)))
        }
        Some(Command::Epsilon { sequences, decay }) => {
            use crate::experiment::epsilon;
            if !(0.5..=0.999).contains(&decay) {
                eprintln!("error: --decay {decay}: expected 0.5 to 0.999");
                return ExitCode::FAILURE;
            }
            let setting = epsilon::Setting {
                decay,
                sequences: sequences.clamp(1, 100_000),
                ..Default::default()
            };
            print!("{}", epsilon::markdown(&setting, &epsilon::table(&setting)));
            ExitCode::SUCCESS
        }
        Some(Command::Check { scene }) => {
            let path = crate::scene::resolve(&scene);
            report(
                crate::scene::Scene::load(&path)
                    .and_then(|s| crate::experiment::stage::prepare(s, &path, &[]))
                    .map(|s| format!("{}: ok ({} phases)", path.display(), s.scene.phases.len()))
                    .map_err(|e| e.to_string()),
            )
        }
        Some(Command::Import {
            file,
            scene_out,
            fps,
            plane,
            keypoints_out,
            snapshots,
        }) => {
            let plane = match plane.as_str() {
                "frontal" => crate::demonstration::retarget::Plane::Frontal,
                "sagittal" => crate::demonstration::retarget::Plane::Sagittal,
                "sagittal-left" => crate::demonstration::retarget::Plane::SagittalFacingLeft,
                other => {
                    eprintln!(
                        "error: --plane {other}: expected frontal, sagittal or sagittal-left"
                    );
                    return ExitCode::FAILURE;
                }
            };
            let options = crate::experiment::import::ImportOptions {
                fps,
                plane,
                scene_out,
                keypoints_out,
                snapshots,
            };
            report(crate::experiment::import::import_command(&file, &options))
        }
        Some(Command::SaveLargest { file }) => report(
            crate::persist::save(&file, &crate::persist::largest_network())
                .map(|_| String::new())
                .map_err(|e| e.to_string()),
        ),
        Some(Command::Skeleton { json }) => {
            let skeleton = crate::body::skeleton::Skeleton::humanoid();
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&crate::body::skeleton_json(&skeleton))
                        .expect("json")
                );
            } else {
                print!("{}", crate::body::skeleton_table(&skeleton));
            }
            ExitCode::SUCCESS
        }
        Some(Command::Lab {
            scene,
            screenshot,
            frames,
            session,
        }) => crate::lab::run(crate::lab::LabOptions {
            scene: scene.map(|s| crate::scene::resolve(&s)),
            screenshot,
            frames,
            session,
        }),
        None => crate::lab::run(crate::lab::LabOptions::default()),
    }
}

fn report(result: Result<String, String>) -> ExitCode {
    match result {
        Ok(summary) => {
            if !summary.is_empty() {
                println!("{summary}");
            }
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
