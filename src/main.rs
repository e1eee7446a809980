//! The `facebake` command line. Thin: parse arguments, set up threads, call the library,
//! print the report. Exit codes: 0 done, 1 bake failed, 2 bad usage or bad recipe.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// glTF asset baker for facial expression cloning.
#[derive(Parser)]
#[command(name = "facebake", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bake a recipe: solve every clip onto every character and write glTF files.
    Bake {
        /// The YAML recipe.
        recipe: PathBuf,
        /// Output folder (default: the recipe's `output.dir`, relative to the recipe).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores). The output does not depend on it.
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
        /// Also write the report as JSON to this file.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Print the report as JSON on stdout instead of the summary.
        #[arg(long)]
        json: bool,
        /// Print nothing on success.
        #[arg(long, short = 'q')]
        quiet: bool,
        /// Bake every character, even those whose lock file says they are up to date.
        #[arg(long)]
        force: bool,
        /// Bake only shard K of N (`--shard 2/4`): characters i with i mod N = K - 1.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Write a Make/Ninja depfile listing every file each output was made from.
        #[arg(long)]
        depfile: Option<PathBuf>,
    },
    /// Check that the outputs on disk match the recipe and its inputs (exit 1 and name the
    /// stale files if not): the check a CI job runs.
    Verify {
        recipe: PathBuf,
        /// Output folder (default: the recipe's `output.dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Verify only shard K of N.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
    },
    /// Write a commented starter recipe for one target mesh and one capture, with the
    /// neutral frame, stable markers and clips suggested from the capture.
    Init {
        /// Target mesh (.glb, .gltf or .obj).
        #[arg(long)]
        mesh: PathBuf,
        /// Motion capture (.trc, .c3d or .csv).
        #[arg(long)]
        mocap: PathBuf,
        /// Marker map (YAML with a `markers:` mapping); without it the recipe lists the
        /// capture's markers to be mapped.
        #[arg(long)]
        markers: Option<PathBuf>,
        /// Character name (default: the mesh's file name).
        #[arg(long)]
        name: Option<String>,
        /// The recipe to write.
        #[arg(long, short = 'o', default_value = "recipe.yaml")]
        out: PathBuf,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Check a recipe without solving: parse it, load its meshes and clips, map markers.
    Check { recipe: PathBuf },
    /// Time the solve on a case in the Python peer's format (DIR/mesh.obj,
    /// DIR/constraints.json, DIR/frames.npy): factor, per-frame and total seconds, memory.
    Bench {
        /// Case folder (written by shared/peers/make_case.py, or by `--make`).
        #[arg(long)]
        case: PathBuf,
        /// Weight scheme: convex, cotangent (alias cotan) or uniform.
        #[arg(long, default_value = "convex")]
        weights: String,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Write the solved positions, float64 (frames, n, 3), as .npy.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
    },
    /// Summarise a mocap file (markers, frames, rate, units, gaps) or a glTF file (meshes,
    /// targets, animations, sizes).
    Inspect {
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure every cloning method against ground truth (an eval recipe): a table on
    /// stdout, JSON with --report, and the Markdown tables and pictures the recipe names.
    Eval {
        /// The eval recipe (YAML), e.g. recipes/eval/ict.yaml.
        recipe: PathBuf,
        /// Also write the report as JSON to this file.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write the recipe's outputs into this folder instead of where the recipe says.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Numbers only: skip the contact sheet and the marker picture.
        #[arg(long)]
        no_sheet: bool,
        /// Rewrite the recipe's marker map from its `placement` section, then stop.
        #[arg(long)]
        place_markers: bool,
        /// Print the report as JSON on stdout instead of the table.
        #[arg(long)]
        json: bool,
        /// Worker threads (default: all cores). The numbers do not depend on it.
        #[arg(long, short = 'j')]
        jobs: Option<usize>,
    },
    /// Write the demo fixtures (head mesh, marker map, synthetic 41-marker capture).
    Fixtures {
        /// Output folder.
        #[arg(long, default_value = "fixtures")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(facebake::Error::Stale(_)) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_usage() { 2 } else { 1 })
        }
    }
}

/// Sizes the global rayon pool (`--jobs`); outputs do not depend on it.
fn set_threads(jobs: Option<usize>) {
    if let Some(n) = jobs {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
            .expect("the global pool is set once, here");
    }
}

/// `K/N` with 1 <= K <= N.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 1/4")?;
    let (k, n): (usize, usize) = (
        k.parse().map_err(|_| "K is not a number")?,
        n.parse().map_err(|_| "N is not a number")?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {k}/{n}: need 1 <= K <= N"));
    }
    Ok((k, n))
}

fn run(cli: Cli) -> facebake::Result<()> {
    // Outer parallelism is over frames and characters: faer runs sequentially inside,
    // so results are bit-identical for any thread count.
    faer::set_global_parallelism(faer::Par::Seq);
    match cli.command {
        Command::Bake {
            recipe,
            out,
            jobs,
            report,
            json,
            quiet,
            force,
            shard,
            depfile,
        } => {
            set_threads(jobs);
            let plan = facebake::recipe::plan::load(&recipe, out.as_deref())?;
            let rep =
                facebake::bake::bake_with(&plan, &facebake::bake::BakeOptions { force, shard })?;
            if let Some(path) = depfile {
                let mine = facebake::bake::shard_characters(&plan, shard);
                let text = facebake::manifest::depfile(&plan, &mine);
                facebake::export::write::write_atomic(&path, text.as_bytes())
                    .map_err(|e| facebake::Error::io(&path, e))?;
            }
            let text = serde_json::to_string_pretty(&rep).expect("report serializes");
            if let Some(path) = report {
                facebake::export::write::write_atomic(&path, format!("{text}\n").as_bytes())
                    .map_err(|e| facebake::Error::io(&path, e))?;
            }
            if json {
                println!("{text}");
            } else if !quiet {
                print!("{}", rep.summary());
            }
            Ok(())
        }
        Command::Verify { recipe, out, shard } => {
            let plan = facebake::recipe::plan::load(&recipe, out.as_deref())?;
            let mut stale = 0;
            for ch in facebake::bake::shard_characters(&plan, shard) {
                match facebake::manifest::check(&plan, ch)? {
                    None => println!("ok {}", ch.name),
                    Some(why) => {
                        stale += 1;
                        println!("stale {}: {why}", ch.name);
                    }
                }
            }
            if stale > 0 {
                eprintln!(
                    "error: {stale} output(s) do not match the recipe and its inputs; bake again"
                );
                return Err(facebake::Error::Stale(stale));
            }
            Ok(())
        }
        Command::Init {
            mesh,
            mocap,
            markers,
            name,
            out,
            force,
        } => {
            if out.exists() && !force {
                return Err(facebake::Error::Usage(format!(
                    "{} exists; use --force to overwrite it",
                    out.display()
                )));
            }
            let opts = facebake::init::InitOptions {
                mesh,
                mocap,
                markers,
                recipe: out.clone(),
                name,
            };
            let (text, notes) = facebake::init::starter_recipe(&opts)?;
            facebake::export::write::write_atomic(&out, text.as_bytes())
                .map_err(|e| facebake::Error::io(&out, e))?;
            for n in notes {
                eprintln!("note: {n}");
            }
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Check { recipe } => {
            let plan = facebake::recipe::plan::load(&recipe, None)?;
            let summary = facebake::bake::check(&plan)?;
            print!("{summary}");
            Ok(())
        }
        Command::Bench {
            case,
            weights,
            json,
            out,
            jobs,
        } => {
            set_threads(jobs);
            let opts = facebake::bench::BenchOptions { case, weights, out };
            let result = facebake::bench::run(&opts)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&result).expect("bench result serializes")
                );
            } else {
                print!("{}", result.table());
            }
            Ok(())
        }
        Command::Inspect { file, json } => {
            let summary = facebake::inspect::inspect(&file)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&summary).expect("summary serializes")
                );
            } else {
                print!("{}", summary.text());
            }
            Ok(())
        }
        Command::Eval {
            recipe,
            report,
            out,
            no_sheet,
            place_markers,
            json,
            jobs,
        } => {
            set_threads(jobs);
            if place_markers {
                let (path, summary) = facebake::eval::place_markers(&recipe, out.as_deref())?;
                print!("{summary}");
                println!("wrote {}", path.display());
                return Ok(());
            }
            let opts = facebake::eval::RunOptions {
                report,
                out_dir: out,
                no_sheet,
            };
            let res = facebake::eval::run(&recipe, &opts)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&res.report).expect("the report serializes")
                );
            } else {
                print!("{}", res.report.table());
            }
            for p in &res.written {
                eprintln!("wrote {}", p.display());
            }
            Ok(())
        }
        Command::Fixtures { out } => {
            let written = facebake::fixtures::write_all(&out)?;
            for p in written {
                println!("{}", p.display());
            }
            Ok(())
        }
    }
}
