//! The `facebake` command line. Thin: parse arguments, set up threads, call the library,
//! print the report. Exit codes: 0 done, 1 bake failed, 2 bad usage or bad recipe.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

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
    Bake(BakeArgs),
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
        /// Verify only this character (repeat for more).
        #[arg(long = "character", value_name = "NAME")]
        characters: Vec<String>,
    },
    /// List, without baking, every file each character's bake reads and writes (one
    /// build action per character for Bazel, Buck2, Ninja or Make: docs/ci.md).
    Inputs {
        recipe: PathBuf,
        /// Output folder (default: the recipe's `output.dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only this character (repeat for more).
        #[arg(long = "character", value_name = "NAME")]
        characters: Vec<String>,
        /// Only the characters of shard K of N.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Print JSON (docs/ci.md has its shape).
        #[arg(long)]
        json: bool,
    },
    /// Write a commented starter recipe for one target mesh and one capture, with the
    /// neutral frame, stable markers and clips suggested from the capture.
    Init(InitArgs),
    /// Print the recipe's JSON Schema (what docs/recipe.schema.json holds), or write it.
    Schema {
        /// Write it to this file instead of stdout.
        #[arg(long, short = 'o')]
        out: Option<PathBuf>,
    },
    /// Check a recipe without solving: parse it, load its meshes and clips, map markers.
    Check { recipe: PathBuf },
    /// Time the solve on a case in the Python peer's format (DIR/mesh.obj,
    /// DIR/constraints.json, DIR/frames.npy): factor, per-frame and total seconds, memory.
    /// Or, with --bake-case DIR, write a bake case of any size to time whole bakes with.
    Bench(BenchArgs),
    /// Summarise a mocap file (markers, frames, rate, units, gaps) or a glTF file (meshes,
    /// targets, animations, sizes).
    Inspect {
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Frame rate of a CSV capture that does not state one (no time column).
        #[arg(long, value_name = "HZ", value_parser = parse_rate)]
        rate: Option<f64>,
    },
    /// Write the viewer page for a glTF file on disk (as `output.viewer` writes it beside a
    /// bake): one self-contained .html with the file inside it, a slider per morph target
    /// and the clips.
    View {
        file: PathBuf,
        /// The page (default: FILE with `.html`).
        #[arg(long, short = 'o')]
        out: Option<PathBuf>,
        /// Overwrite an existing page.
        #[arg(long)]
        force: bool,
    },
    /// Measure every cloning method against ground truth (an eval recipe): a table on
    /// stdout, JSON with --report, and the Markdown tables and pictures the recipe names.
    Eval(EvalArgs),
    /// Marker maps: fit one from landmarks, read one from glTF nodes, check, preview.
    Markers {
        #[command(subcommand)]
        command: MarkersCommand,
    },
    /// Write the demo fixtures (head mesh, marker map, synthetic 41-marker capture).
    Fixtures {
        /// Output folder.
        #[arg(long, default_value = "fixtures")]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
struct EvalArgs {
    /// The eval recipe (YAML), e.g. recipes/eval/ict.yaml; or a capture recipe
    /// (`capture:`, e.g. recipes/eval/capture_suzanne.yaml): a real capture cloned
    /// with every method onto a target, as a contact sheet.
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
    #[arg(long, short = 'j', value_parser = parse_jobs)]
    jobs: Option<usize>,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Case folder (written by shared/peers/make_case.py).
    #[arg(
        long,
        required_unless_present = "bake_case",
        conflicts_with = "bake_case"
    )]
    case: Option<PathBuf>,
    /// Write a bake case into DIR instead: the demo head at --vertices, the demo
    /// capture repeated to --frames, and a recipe in --targets mode (docs/performance.md).
    #[arg(long, value_name = "DIR")]
    bake_case: Option<PathBuf>,
    /// --bake-case: about this many vertices on the head.
    #[arg(long, default_value_t = 4940, requires = "bake_case")]
    vertices: usize,
    /// --bake-case: frames in the take.
    #[arg(long, default_value_t = 1000, requires = "bake_case")]
    frames: usize,
    /// --bake-case: the recipe's `output.targets` (keyshapes, frames or basis). With
    /// basis the recipe sets `rotations: 0`; the others keep the solve defaults.
    #[arg(long, default_value = "basis", requires = "bake_case", value_parser = parse_targets)]
    targets: facebake::pipeline::recipe::TargetsMode,
    /// Weight scheme: convex, cotangent (alias cotan) or uniform.
    #[arg(long, default_value = "convex")]
    weights: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Write the solved positions, float64 (frames, n, 3), as .npy.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also run the Python peer on the case (shared/peers/laplacian_peer.py), after our
    /// measurements, with CHOLMOD and with its response basis, and print the ratios.
    #[arg(long, value_name = "SCRIPT", conflicts_with = "bake_case")]
    peer: Option<PathBuf>,
    /// The Python for --peer (shared/peers/setup.sh makes /tmp/peer-venv).
    #[arg(long, default_value = "python3", requires = "peer")]
    peer_python: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j', value_parser = parse_jobs)]
    jobs: Option<usize>,
}

#[derive(clap::Args)]
struct InitArgs {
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
    /// Frame rate of a CSV capture that does not state one (no time column); written
    /// into the recipe as the expression set's `rate_hz`.
    #[arg(long, value_name = "HZ", value_parser = parse_rate)]
    rate: Option<f64>,
    /// The recipe to write.
    #[arg(long, short = 'o', default_value = "recipe.yaml")]
    out: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct BakeArgs {
    /// The YAML recipe.
    recipe: PathBuf,
    /// Output folder (default: the recipe's `output.dir`, relative to the recipe).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). The output does not depend on it.
    #[arg(long, short = 'j', value_parser = parse_jobs)]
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
    /// Bake only this character (repeat for more): one build action per character.
    #[arg(long = "character", value_name = "NAME")]
    characters: Vec<String>,
}

/// Which mesh primitive, as in a recipe's character.
#[derive(clap::Args)]
struct TargetArgs {
    /// Target mesh: .glb, .gltf or .obj.
    target: PathBuf,
    /// glTF node whose mesh is used.
    #[arg(long)]
    node: Option<String>,
    /// glTF mesh name (when --node is not given).
    #[arg(long)]
    mesh_name: Option<String>,
    /// Primitive of that mesh.
    #[arg(long, default_value_t = 0)]
    primitive: usize,
    /// Units of an OBJ's coordinates: mm, cm or m (default m).
    #[arg(long, value_parser = parse_units)]
    units: Option<facebake::io::mocap::Units>,
}

impl TargetArgs {
    fn spec(&self) -> facebake::tools::markers::TargetSpec {
        facebake::tools::markers::TargetSpec {
            path: self.target.clone(),
            select: facebake::io::mesh::gltf_load::MeshSelect {
                node: self.node.clone(),
                mesh: self.mesh_name.clone(),
                primitive: self.primitive,
                parts: Vec::new(),
            },
            units: self.units,
        }
    }
}

fn parse_units(s: &str) -> Result<facebake::io::mocap::Units, String> {
    facebake::io::mocap::Units::parse(s).ok_or_else(|| format!("`{s}`: expected mm, cm or m"))
}

fn parse_up(s: &str) -> Result<facebake::pipeline::recipe::UpAxis, String> {
    match s {
        "y" | "Y" => Ok(facebake::pipeline::recipe::UpAxis::Y),
        "z" | "Z" => Ok(facebake::pipeline::recipe::UpAxis::Z),
        _ => Err(format!("`{s}`: expected y or z")),
    }
}

#[derive(Subcommand)]
enum MarkersCommand {
    /// Fit a source's neutral markers onto the target from 4-8 landmarks; write the map.
    Fit {
        #[command(flatten)]
        target: TargetArgs,
        /// Source neutral markers: a mocap file (.trc, .c3d, .csv) or a points YAML.
        #[arg(long)]
        source: PathBuf,
        /// Row of the mocap file that is the neutral pose (0-based).
        #[arg(long, default_value_t = 0)]
        neutral_frame: usize,
        /// Units of the source when the file does not state them.
        #[arg(long, value_parser = parse_units)]
        source_units: Option<facebake::io::mocap::Units>,
        /// Up axis of the source: y or z.
        #[arg(long, value_parser = parse_up)]
        up_axis: Option<facebake::pipeline::recipe::UpAxis>,
        /// Landmarks as a marker-map YAML (marker name -> vertex or point on the target).
        #[arg(long)]
        landmarks: Option<PathBuf>,
        /// A landmark: NAME=VERTEX or NAME=X,Y,Z (repeat; wins over --landmarks).
        #[arg(long = "landmark")]
        landmark: Vec<String>,
        /// Iterated-closest-point passes after the landmark warp (0: none, the default).
        #[arg(long, default_value_t = 0)]
        iterations: usize,
        /// Similarity only: no landmark warp (landmarks then miss their places by the
        /// similarity's residual before projection).
        #[arg(long)]
        no_warp: bool,
        /// Width of the warp's Gaussian, in the mesh's metres (default: landmark spacing).
        #[arg(long)]
        sigma: Option<f64>,
        /// Ridge penalty of the refinement: larger keeps the cloud's shape.
        #[arg(long, default_value_t = 0.1)]
        stiffness: f64,
        /// Project onto every triangle, not only the outer surface seen from the front.
        #[arg(long)]
        all_triangles: bool,
        /// The marker map to write (YAML, for a recipe's marker_file).
        #[arg(long)]
        out: PathBuf,
    },
    /// Read a map from glTF nodes named like markers (empties placed in Blender).
    Nodes {
        #[command(flatten)]
        target: TargetArgs,
        /// File holding the marker nodes (default: the target itself).
        #[arg(long)]
        nodes: Option<PathBuf>,
        /// The marker map to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Check a map on its target: distances and regions (exit 1 when a marker is flagged).
    Check {
        #[command(flatten)]
        target: TargetArgs,
        /// The marker map (YAML).
        #[arg(long)]
        map: PathBuf,
    },
    /// PNG of the target with the markers and their names: front and three-quarter views.
    Preview {
        #[command(flatten)]
        target: TargetArgs,
        /// The marker map (YAML).
        #[arg(long)]
        map: PathBuf,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Picture height in pixels.
        #[arg(long, default_value_t = 720)]
        height: u32,
    },
}

fn markers(cmd: MarkersCommand) -> facebake::Result<()> {
    use facebake::tools::markers as mk;
    match cmd {
        MarkersCommand::Fit {
            target,
            source,
            neutral_frame,
            source_units,
            up_axis,
            landmarks,
            landmark,
            iterations,
            no_warp,
            sigma,
            stiffness,
            all_triangles,
            out,
        } => {
            let req = mk::FitRequest {
                target: target.spec(),
                source,
                neutral_frame,
                source_units,
                up_axis,
                landmarks_file: landmarks,
                landmarks: landmark,
                options: mk::FitOptions {
                    landmark_warp: !no_warp,
                    iterations,
                    sigma,
                    stiffness,
                    surface: if all_triangles {
                        mk::SurfaceMode::All
                    } else {
                        mk::SurfaceMode::Outer
                    },
                },
                out: out.clone(),
            };
            let (_, summary) = mk::run_fit(&req)?;
            print!("{summary}");
            println!("wrote {}", out.display());
            Ok(())
        }
        MarkersCommand::Nodes { target, nodes, out } => {
            let (text, _) = mk::run_nodes(&target.spec(), nodes.as_deref(), &out)?;
            print!("{text}");
            println!("wrote {}", out.display());
            Ok(())
        }
        MarkersCommand::Check { target, map } => {
            let c = mk::run_check(&target.spec(), &map)?;
            print!("{}", c.text);
            if c.flags.is_empty() {
                Ok(())
            } else {
                Err(facebake::Error::Stale(c.flags.len()))
            }
        }
        MarkersCommand::Preview {
            target,
            map,
            out,
            height,
        } => {
            let text = mk::run_preview(&target.spec(), &map, &out, height)?;
            print!("{text}");
            println!("wrote {}", out.display());
            Ok(())
        }
    }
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

/// Progress bars on stderr (indicatif), drawn only when stderr is a terminal and the
/// user did not ask for `--quiet` or `--json`. Only stderr: results stay byte-stable.
struct Bars {
    bar: indicatif::ProgressBar,
}

impl Bars {
    fn new(wanted: bool) -> Self {
        let target = if wanted && std::io::stderr().is_terminal() {
            indicatif::ProgressDrawTarget::stderr()
        } else {
            indicatif::ProgressDrawTarget::hidden()
        };
        Bars {
            bar: indicatif::ProgressBar::with_draw_target(None, target),
        }
    }

    fn done(&self) {
        self.bar.finish_and_clear();
    }
}

impl facebake::pipeline::progress::Progress for Bars {
    fn start(&self, character: &str, stage: facebake::pipeline::progress::Stage, total: u64) {
        use facebake::pipeline::progress::Stage;
        let template = match stage {
            Stage::Write => "{prefix} {msg:13} [{bar:30}] {bytes}/{total_bytes} {elapsed}",
            Stage::Factor => "{prefix} {msg:13} {spinner} {elapsed}",
            Stage::Solve => "{prefix} {msg:13} [{bar:30}] {pos}/{len} frames {elapsed}",
            Stage::Prepare => "{prefix} {msg:13} [{bar:30}] {pos}/{len} clips {elapsed}",
            Stage::Build => "{prefix} {msg:13} [{bar:30}] {pos}/{len} targets {elapsed}",
        };
        let style = indicatif::ProgressStyle::with_template(template)
            .expect("the templates are valid")
            .progress_chars("=> ");
        self.bar.reset();
        self.bar.set_style(style);
        self.bar.set_length(total);
        self.bar.set_prefix(character.to_string());
        self.bar.set_message(stage.as_str());
        if stage == Stage::Factor {
            self.bar.enable_steady_tick(Duration::from_millis(120));
        } else {
            self.bar.disable_steady_tick();
        }
    }

    fn advance(&self, n: u64) {
        self.bar.inc(n);
    }
}

/// Sizes the global rayon pool (`--jobs`); outputs do not depend on it.
fn set_threads(jobs: Option<usize>) {
    if let Some(n) = jobs {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .expect("the global pool is set once, here");
    }
}

/// `--jobs N`, N >= 1.
fn parse_jobs(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("0 threads cannot do the work; give 1 or more (default: all cores)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

fn parse_targets(s: &str) -> Result<facebake::pipeline::recipe::TargetsMode, String> {
    use facebake::pipeline::recipe::TargetsMode;
    TargetsMode::parse(s).ok_or_else(|| {
        let names: Vec<&str> = TargetsMode::ALL.iter().map(|m| m.as_str()).collect();
        format!("one of {}", names.join(", "))
    })
}

fn parse_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(r),
        Ok(_) => Err("a frame rate is a positive number of frames per second".into()),
        Err(e) => Err(e.to_string()),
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
    // A bad or unavailable FACEBAKE_SIMD is an error before any work.
    facebake::solve::simd::init().map_err(facebake::Error::Usage)?;
    match cli.command {
        Command::Bake(args) => bake(args),
        Command::Verify {
            recipe,
            out,
            shard,
            characters,
        } => {
            let plan = facebake::pipeline::recipe::plan::load(&recipe, out.as_deref())?;
            let mut stale = 0;
            for ch in facebake::pipeline::bake::select_characters(&plan, shard, &characters)? {
                match facebake::pipeline::manifest::check(&plan, ch)? {
                    None => println!("ok {}", ch.name),
                    Some(why) => {
                        stale += 1;
                        println!("stale {}: {why}", ch.name);
                    }
                }
            }
            if stale > 0 {
                eprintln!(
                    "error: {}; bake again",
                    if stale == 1 {
                        "1 output does not match the recipe and its inputs".to_string()
                    } else {
                        format!("{stale} outputs do not match the recipe and its inputs")
                    }
                );
                return Err(facebake::Error::Stale(stale));
            }
            Ok(())
        }
        Command::Inputs {
            recipe,
            out,
            characters,
            shard,
            json,
        } => {
            let plan = facebake::pipeline::recipe::plan::load(&recipe, out.as_deref())?;
            let mine = facebake::pipeline::bake::select_characters(&plan, shard, &characters)?;
            let graph = facebake::pipeline::manifest::build_graph(&plan, &mine);
            print_json_or_text(json, &graph, || graph.text());
            Ok(())
        }
        Command::Init(args) => init(args),
        Command::Schema { out } => {
            let text = facebake::pipeline::recipe::schema::recipe_schema_text();
            match out {
                Some(path) => facebake::export::write::write_atomic(&path, text.as_bytes())
                    .map_err(|e| facebake::Error::io(&path, e))?,
                None => print!("{text}"),
            }
            Ok(())
        }
        Command::Check { recipe } => {
            let plan = facebake::pipeline::recipe::plan::load(&recipe, None)?;
            let summary = facebake::pipeline::bake::check(&plan)?;
            print!("{summary}");
            Ok(())
        }
        Command::Bench(args) => bench(args),
        Command::Inspect { file, json, rate } => {
            let summary = facebake::tools::inspect::inspect_with(
                &file,
                &facebake::io::mocap::LoadOptions::with_rate(rate),
            )?;
            print_json_or_text(json, &summary, || summary.text());
            Ok(())
        }
        Command::View { file, out, force } => {
            let (page, bytes) = facebake::tools::view::view(&file, out.as_deref(), force)?;
            println!("wrote {} ({:.1} MB)", page.display(), bytes as f64 / 1e6);
            if let Some(w) = facebake::export::viewer::size_warning(bytes) {
                eprintln!("warning: {w}");
            }
            Ok(())
        }
        Command::Eval(args) => eval(args),
        Command::Markers { command } => markers(command),
        Command::Fixtures { out } => {
            let written = facebake::tools::fixtures::write_all(&out)?;
            for p in written {
                println!("{}", p.display());
            }
            Ok(())
        }
    }
}

/// `value` as pretty JSON with `json`, else `text()`, on stdout.
fn print_json_or_text(json: bool, value: &impl serde::Serialize, text: impl FnOnce() -> String) {
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(value).expect("the result serializes")
        );
    } else {
        print!("{}", text());
    }
}

fn bake(args: BakeArgs) -> facebake::Result<()> {
    let BakeArgs {
        recipe,
        out,
        jobs,
        report,
        json,
        quiet,
        force,
        shard,
        depfile,
        characters,
    } = args;
    set_threads(jobs);
    let plan = facebake::pipeline::recipe::plan::load(&recipe, out.as_deref())?;
    let bars = Bars::new(!quiet && !json);
    let opts = facebake::pipeline::bake::BakeOptions {
        force,
        shard,
        characters,
    };
    let rep = facebake::pipeline::bake::bake_each(&plan, &opts, &bars);
    bars.done();
    let (rep, failures) = rep?;
    if let Some(path) = depfile {
        let mine = facebake::pipeline::bake::select_characters(&plan, shard, &opts.characters)?;
        let text = facebake::pipeline::manifest::depfile(&plan, &mine);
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
    if failures.is_empty() {
        return Ok(());
    }
    let n = failures.len();
    if n == rep.characters.len() {
        // Nothing else was baked: the error (and its exit code) as it is.
        return Err(facebake::Error::from_many(
            failures.into_iter().map(|f| f.error).collect(),
        ));
    }
    let names: Vec<String> = failures.iter().map(|f| f.character.clone()).collect();
    for f in failures {
        eprintln!("error: {}", f.error);
    }
    eprintln!(
        "error: {} of {} failed ({}); the others are written, and a rerun bakes only what is not up to date",
        n,
        facebake::core::text::count(rep.characters.len(), "character"),
        names.join(", ")
    );
    Err(facebake::Error::Stale(n))
}

fn init(args: InitArgs) -> facebake::Result<()> {
    let InitArgs {
        mesh,
        mocap,
        markers,
        name,
        rate,
        out,
        force,
    } = args;
    if out.exists() && !force {
        return Err(facebake::Error::Usage(format!(
            "{} exists; use --force to overwrite it",
            out.display()
        )));
    }
    let opts = facebake::tools::init::InitOptions {
        mesh,
        mocap,
        markers,
        recipe: out.clone(),
        name,
        rate_hz: rate,
    };
    let (text, notes) = facebake::tools::init::starter_recipe(&opts)?;
    facebake::export::write::write_atomic(&out, text.as_bytes())
        .map_err(|e| facebake::Error::io(&out, e))?;
    for n in notes {
        eprintln!("note: {n}");
    }
    println!("wrote {}", out.display());
    Ok(())
}

fn bench(args: BenchArgs) -> facebake::Result<()> {
    let BenchArgs {
        case,
        bake_case,
        vertices,
        frames,
        targets,
        weights,
        json,
        out,
        peer,
        peer_python,
        jobs,
    } = args;
    if let Some(dir) = bake_case {
        let c = facebake::tools::bench::bake_case::write_case(&dir, vertices, frames, targets)?;
        if json {
            println!(
                "{}",
                serde_json::to_string_pretty(&c).expect("bake case serializes")
            );
        } else {
            println!(
                "wrote a bake case: {} vertices ({} x {} grid), {} frames\nbake it: facebake bake {} --out {}",
                c.vertices,
                c.nu,
                c.nv,
                c.frames,
                c.recipe.display(),
                dir.join("out").display()
            );
        }
        return Ok(());
    }
    let case = case.expect("clap requires --case without --bake-case");
    set_threads(jobs);
    let opts = facebake::tools::bench::BenchOptions {
        case,
        weights,
        out,
        peer: peer.map(|script| facebake::tools::bench::peer::PeerOptions {
            script,
            python: peer_python,
        }),
    };
    let result = facebake::tools::bench::run(&opts)?;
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

fn eval(args: EvalArgs) -> facebake::Result<()> {
    let EvalArgs {
        recipe,
        report,
        out,
        no_sheet,
        place_markers,
        json,
        jobs,
    } = args;
    set_threads(jobs);
    if place_markers {
        let (path, summary) = facebake::tools::eval::place_markers(&recipe, out.as_deref())?;
        print!("{summary}");
        println!("wrote {}", path.display());
        return Ok(());
    }
    // (JSON, table, files written) of either kind of eval recipe.
    let (report_json, table, written) =
        if facebake::tools::eval::capture::is_capture_recipe(&recipe) {
            let res = facebake::tools::eval::capture::run(
                &recipe,
                report.as_deref(),
                out.as_deref(),
                no_sheet,
            )?;
            let j = serde_json::to_string_pretty(&res.report);
            (j, res.report.table(), res.written)
        } else {
            let opts = facebake::tools::eval::RunOptions {
                report,
                out_dir: out,
                no_sheet,
            };
            let res = facebake::tools::eval::run(&recipe, &opts)?;
            let j = serde_json::to_string_pretty(&res.report);
            (j, res.report.table(), res.written)
        };
    if json {
        println!("{}", report_json.expect("the report serializes"));
    } else {
        print!("{table}");
    }
    for p in &written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
