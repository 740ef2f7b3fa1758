//! Command-line parsing and dispatch.

mod batch;
mod bench;
mod figure_rank;
mod fuzz;
mod generate;
mod train;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use telligram::{Control, DeviceChoice, Error, Params, PriorChoice, RendererKind, UpdateRule};

#[derive(Parser)]
#[command(
    name = "telligram",
    version,
    about = "Turn a word into a calligram: its letters form a figure that means the word."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a calligram from a text and a prompt (both stages).
    Generate(Box<GenerateArgs>),
    /// Realise (Stage 2) the Stage 1 state saved in a project.json.
    Realize(generate::RealizeArgs),
    /// Run many jobs from a JSON-lines file, one folder each, resumable and shardable.
    Batch(batch::BatchArgs),
    /// List the prompts the silhouette library knows (optionally matching QUERY).
    Prompts {
        query: Option<String>,
        /// How many to list.
        #[arg(long, default_value_t = 50)]
        limit: usize,
        /// List the prompts a neural prior has text embeddings for instead
        /// (`torchscript:DIR`).
        #[arg(long, value_name = "torchscript:DIR")]
        prior: Option<String>,
    },
    /// Train the readability scorer on open fonts (or --eval saved weights).
    TrainScorer(train::TrainArgs),
    /// Time Stage 1 iterations and a whole run.
    Bench(bench::BenchArgs),
    /// Open the desktop app (the default with no command).
    Gui,
    /// Throw mutated inputs at every file loader (project, params, batch,
    /// manifest, silhouette): none may panic or hang.
    Fuzz(fuzz::FuzzArgs),
    /// For finished job folders: where each final calligram and occupancy
    /// ranks among every name of the silhouette library by shape (one JSON
    /// line per folder; an evaluation, not part of a run).
    FigureRank {
        /// Job folders (each with report.json, calligram.png, occupancy.png).
        dirs: Vec<PathBuf>,
    },
}

/// Options shared by every command that runs the pipeline.
#[derive(clap::Args, Clone, Debug)]
pub struct RunOptions {
    /// A TOML or JSON file of parameters (see README); flags override it.
    #[arg(long)]
    pub params: Option<PathBuf>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Which variation (the app's Variation control): the same as --seed.
    #[arg(long, conflicts_with = "seed")]
    pub variation: Option<u64>,
    /// A shipped preset of Figure, Fill and Weight: `Legible`, `Balanced`
    /// (the defaults) or `Figure first`; --figure, --fill and --weight
    /// override it (README, "Presets").
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Figure ↔ Legibility, 0 (legibility first: the letters kept apart, no
    /// stroke across a neighbour; below 0.5 the run starts from the row, not in
    /// the figure) to 1 (the figure first: no readability force, no pose
    /// limits); 0.5 is the defaults. Applied after --params (README, "Controls").
    #[arg(long, value_name = "0..1", allow_negative_numbers = true)]
    pub figure: Option<f64>,
    /// Stroke thickness of the final letters, 0 (half the default width) to 1
    /// (twice it); 0.5 is the defaults: `stage2.radius_factors`.
    #[arg(long, value_name = "0..1", allow_negative_numbers = true)]
    pub weight: Option<f64>,
    /// Stage 1 steps.
    #[arg(long)]
    pub steps: Option<usize>,
    /// VSD particles (1 = SDS).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Stage 1 update rule.
    #[arg(long, value_parser = choice::<UpdateRule>(UpdateRule::NAMES))]
    pub update: Option<UpdateRule>,
    /// Stage 1 renderer.
    #[arg(long, value_parser = choice::<RendererKind>(RendererKind::NAMES))]
    pub renderer: Option<RendererKind>,
    /// The prior: `embedded` (the closed-form silhouette prior, the default) or
    /// `torchscript:DIR` (a diffusion model exported by scripts/export_prior.py).
    #[arg(long, value_name = "embedded|torchscript:DIR")]
    pub prior: Option<String>,
    /// Where Stage 1 and the prior run.
    #[arg(long, value_name = "cpu|cuda|cuda:N")]
    pub device: Option<String>,
    /// How far each letter fills its region, 0 (thin strokes) to 1 (filled,
    /// its counters and the gaps between its strokes kept open): `stage2.fill`.
    #[arg(long, value_name = "0..1", allow_negative_numbers = true)]
    pub fill: Option<f64>,
    /// The letters' font: `Hershey Simplex` (the default), a shipped one
    /// (`DejaVu Sans`, `Liberation Serif`, `League Spartan Black`,
    /// `Dancing Script`, `DejaVu Sans Mono`, `EB Garamond`), a TTF/OTF/TTC file
    /// or an installed family: `layout.font`.
    #[arg(long, value_name = "NAME|FILE")]
    pub font: Option<String>,
}

impl RunOptions {
    /// The params file (or defaults) with the flags applied, validated.
    pub fn params(&self) -> Result<Params> {
        let mut p = match &self.params {
            Some(path) => Params::load(path)?,
            None => Params::default(),
        };
        if let Some(s) = self.steps {
            p.stage1.steps = s;
        }
        if let Some(n) = self.particles {
            p.stage1.particles = n;
        }
        if let Some(u) = self.update {
            p.stage1.update = u;
        }
        if let Some(r) = self.renderer {
            p.stage1.renderer = r;
        }
        if let Some(m) = &self.prior {
            p.prior.model = PriorChoice::parse(m).map_err(|reason| invalid("prior.model", reason))?;
        }
        if let Some(d) = &self.device {
            p.stage1.device = DeviceChoice::parse(d).map_err(|reason| invalid("stage1.device", reason))?;
        }
        if let Some(name) = &self.preset {
            apply_preset(name, &mut p)?;
        }
        apply_controls(
            [self.figure, self.fill, self.weight],
            |c| format!("--{}", c.name()),
            &mut p,
        )?;
        if let Some(f) = &self.font {
            p.layout.font = f.clone();
        }
        p.validate()?;
        Ok(p)
    }

    /// The run's seed: --variation, else --seed.
    pub fn seed(&self) -> u64 {
        self.variation.unwrap_or(self.seed)
    }
}

/// Writes the shipped preset `name`'s Figure, Fill and Weight into `p`.
pub(crate) fn apply_preset(name: &str, p: &mut Params) -> Result<()> {
    let preset = telligram::ShippedPreset::named(name)?;
    preset.applied_to(&telligram::Controls::default()).apply(p);
    Ok(())
}

/// Writes the controls given (Figure, Fill, Weight, in [`Control::ALL`]'s
/// order) into `p`; a value outside [0, 1] is an error naming it as
/// `label` does (`--fill`, `controls.fill`).
pub(crate) fn apply_controls(
    values: [Option<f64>; 3],
    label: impl Fn(Control) -> String,
    p: &mut Params,
) -> Result<()> {
    for (control, value) in Control::ALL.into_iter().zip(values) {
        if let Some(v) = value {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                anyhow::bail!("{}: must be between 0 and 1, got {v}", label(control));
            }
            control.apply(v, p);
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct GenerateArgs {
    /// The text; use a literal "\n" or a real newline for more lines.
    #[arg(long)]
    pub text: String,
    /// The figure: a library prompt ("camel") or a silhouette .svg/.png file.
    #[arg(long)]
    pub prompt: Option<String>,
    /// A silhouette file (SVG or PNG) standing in for a prompt.
    #[arg(long, conflicts_with = "prompt")]
    pub silhouette: Option<PathBuf>,
    #[arg(long)]
    pub out_dir: PathBuf,
    #[command(flatten)]
    pub run: RunOptions,
    /// Stop after Stage 1 (occupancy, report and project only).
    #[arg(long)]
    pub stage1_only: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// A flag's value that the setting `field` cannot take, as the settings'
/// own checks say it.
fn invalid(field: &str, reason: String) -> Error {
    Error::InvalidParam {
        field: field.to_owned(),
        reason,
    }
}

/// A flag that takes one of a settings choice's names (`UpdateRule::NAMES`),
/// parsed into the engine's enum; `--help` lists the names.
fn choice<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: std::str::FromStr<Err = String> + Clone + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Generate(args)) => generate::generate(&args),
        Some(Command::Realize(args)) => generate::realize(&args),
        Some(Command::Batch(args)) => batch::batch(&args),
        Some(Command::Prompts {
            query,
            limit,
            prior: Some(prior),
        }) => neural_prompts(&prior, query.as_deref(), limit),
        Some(Command::Prompts {
            query,
            limit,
            prior: None,
        }) => prompts(query.as_deref(), limit),
        Some(Command::Bench(args)) => bench::bench(&args),
        Some(Command::TrainScorer(args)) => train::train_scorer(&args),
        Some(Command::FigureRank { dirs }) => figure_rank::figure_rank(&dirs),
        Some(Command::Fuzz(args)) => fuzz::fuzz(&args),
        Some(Command::Gui) | None => gui(),
    }
}

/// The prompts of an exported neural prior (its embeddings), optionally those containing `query`.
fn neural_prompts(prior: &str, query: Option<&str>, limit: usize) -> Result<()> {
    use telligram::Manifest;
    let dir = match PriorChoice::parse(prior).map_err(anyhow::Error::msg)? {
        PriorChoice::TorchScript(dir) => dir,
        PriorChoice::Embedded => return prompts(query, limit),
    };
    let m = Manifest::load(&dir)?;
    let q = query.unwrap_or("").to_lowercase();
    let hits: Vec<&String> = m
        .condition
        .prompts
        .keys()
        .filter(|p| !p.is_empty() && p.to_lowercase().contains(&q))
        .take(limit)
        .collect();
    if hits.is_empty() {
        anyhow::bail!(
            "the prior in {} has no prompt matching \"{}\"; add one with: {}",
            dir.display(),
            q,
            telligram::embed_command(&dir, if q.is_empty() { "camel" } else { &q })
        );
    }
    for p in hits {
        println!("{p}");
    }
    Ok(())
}

fn prompts(query: Option<&str>, limit: usize) -> Result<()> {
    let lib = telligram::Library::embedded()?;
    let q = query.unwrap_or("");
    let hits = lib.search(q, limit);
    if hits.is_empty() {
        // Not a library name: say where the lookup takes it (WordNet), if anywhere.
        match lib.resolve(q) {
            Ok(m) => {
                if let Some(line) = m.resolution() {
                    println!("{line}");
                }
                let mut names: Vec<&str> = Vec::new();
                for r in m.entries.iter().filter_map(|&i| lib.records().get(i)) {
                    if !names.contains(&r.name.as_str()) && names.len() < limit {
                        names.push(&r.name);
                    }
                }
                for n in names {
                    println!("{n}");
                }
                return Ok(());
            }
            Err(_) => {
                let near = telligram::suggest_prompts(lib, q, 8);
                anyhow::bail!("no prompt matches \"{q}\"; closest: {}", near.join(", "));
            }
        }
    }
    for r in hits {
        println!("{}", r.name);
    }
    Ok(())
}

/// Starts the app binary that sits next to this one.
fn gui() -> Result<()> {
    let me = std::env::current_exe().context("cannot locate the telligram binary")?;
    let app = me.with_file_name("telligram-ui");
    let status = std::process::Command::new(&app).status().with_context(|| {
        format!(
            "cannot start the app {} (build it with scripts/setup.sh)",
            app.display()
        )
    })?;
    if !status.success() {
        anyhow::bail!("the app exited with {status}");
    }
    Ok(())
}

/// The readability scorer shipped in `assets/` for letters in `font` (`layout.font`).
pub fn scorer(font: &str) -> Result<Box<dyn telligram::Readability>> {
    Ok(Box::new(telligram::Scorer::for_font(font)?))
}
