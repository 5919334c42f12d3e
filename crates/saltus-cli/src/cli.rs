//! Raw flags. They are validated into library types in `commands`.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "saltus",
    version,
    about = "Exact simulation of a person jumping on a vibrating structure",
    long_about = "Exact simulation of a person jumping on a vibrating structure.\n\n\
        The model of Alexander, Macdonald & Champneys (2017): a mass-spring-damper person on a \
        floor moving as eta cos(Omega tau), with contact and flight phases. Each phase is solved \
        in closed form and every take-off and touch-down is located exactly.",
    after_help = "Examples:\n  \
        saltus simulate --gamma 0.1 --omega 0.9 --eta 1.0 --json\n  \
        saltus simulate --eta 2.2 --periods 300 --out run.csv --events events.csv\n  \
        saltus simulate --eta 1.8 --si\n  \
        saltus grazing-eta --omega 0.9 --gamma 0.1",
    allow_negative_numbers = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one run: events, Poincare points, per-period statistics, dense samples.
    #[command(
        after_help = "Examples:\n  \
            saltus simulate --gamma 0.1 --omega 0.9 --eta 1.0            period-1 jumping\n  \
            saltus simulate --eta 1.8 --json                             period-2 jumping, JSON summary\n  \
            saltus simulate --eta 2.2 --out run.csv --events ev.csv      chaotic jumping, samples and events\n  \
            saltus simulate --eta 0.2 --z0 -0.5 --zdot0 0.1 --si         bobbing from a given state, SI units\n  \
            saltus simulate --scenario examples/scenarios/grandstand.toml --out run.csv --si\n  \
            saltus simulate --people 150 --structure-hz 4 --rate-hz 2 --actuator-bw 2 --json\n\n\
            With --scenario FILE (docs/scenario.md) or any one-group flag (--person-damping, --mass-kg, \
            --people, --structure-hz, --structure-damping, --modal-mass-kg, --rate-hz, --actuator-bw, \
            --shaker-n; with --person-hz) the crowd is simulated on a structure that responds.\n\n\
            Outputs are written to a temporary file and renamed, so a failed run leaves none.",
        allow_negative_numbers = true
    )]
    Simulate(SimulateArgs),
    /// Sweep one parameter with continued initial conditions: a bifurcation diagram.
    #[command(
        after_help = "Examples:\n  \
            saltus sweep --param eta --start 0 --stop 3 --steps 3001 --plot fig6.png\n  \
            saltus sweep --param eta --start 2.3 --stop 2.5 --steps 201 --direction both --json\n  \
            saltus sweep --param omega --start 0.8 --stop 1.2 --steps 401 --eta 1.5 --out sweep.csv\n  \
            saltus sweep --scenario examples/scenarios/grandstand.toml --param rate_hz --start 1.5 --stop 2.5 --steps 101 --out sweep.csv",
        allow_negative_numbers = true
    )]
    Sweep(SweepArgs),
    /// Find a periodic orbit by Newton shooting: its Floquet multipliers and stability.
    #[command(
        after_help = "Examples:\n  \
            saltus orbit --eta 1.0 --period 1 --json\n  \
            saltus orbit --eta 1.8 --period 2 --guess -1.5,3.0\n  \
            saltus orbit --scenario examples/scenarios/grandstand.toml --period 1 --json",
        allow_negative_numbers = true
    )]
    Orbit(OrbitArgs),
    /// Continue a periodic orbit in a parameter: folds, period doublings, grazings, branch switching.
    #[command(
        name = "continuation",
        after_help = "Examples:\n  \
            saltus continuation --param eta --start 0.1 --stop 2.1 --json\n  \
            saltus continuation --param eta --start 0.1 --stop 2.1 --plot branches.png --out branches.csv\n  \
            saltus continuation --scenario examples/scenarios/grandstand.toml --param rate_hz --start 1.8 --stop 2.2 --out branches.csv --json\n\n\
            The old name `saltus continue` (and --from, --to, --start z,zdot, --state) is accepted \
            with a warning.",
        allow_negative_numbers = true
    )]
    Continuation(ContinueArgs),
    /// All Lyapunov exponents of the stroboscopic map, with the sum rule checked (several modes on
    /// the crowd engine).
    #[command(
        after_help = "Examples:\n  \
            saltus lyapunov --eta 2.2 --periods 20000 --json\n  \
            saltus lyapunov --scenario examples/scenarios/grandstand.toml --periods 2000 --json\n  \
            saltus lyapunov --scenario examples/scenarios/two_mode_tier.toml --json",
        allow_negative_numbers = true
    )]
    Lyapunov(LyapunovArgs),
    /// A two-parameter regime map (in parallel, continued along rows), whole or as a shard.
    #[command(
        after_help = "Examples:\n  \
            saltus map --x-axis omega:0.5:1.5:400 --y-axis eta:0:3:400 --out map.csv --plot map.png\n  \
            saltus map --x-axis omega:0.5:1.5:50 --y-axis eta:0:3:50 --shard 1/2 --out part1.csv\n  \
            saltus map --x-axis omega:0.5:1.5:50 --y-axis eta:0:3:50 --shard 2/2 --out part2.csv\n  \
            saltus merge part1.csv part2.csv --out map.csv\n  \
            saltus map --scenario examples/scenarios/grandstand.toml --x-axis rate_hz:1.5:2.5:50 --y-axis mu:0.1:0.5:50 --shard 1/2 --out part1.csv",
        allow_negative_numbers = true
    )]
    Map(MapArgs),
    /// Join the shards of a map into the file a single run writes, refusing shards of different
    /// runs and damaged ones.
    Merge(MergeArgs),
    /// Basins of attraction: which attractor each initial condition goes to.
    #[command(
        after_help = "Examples:\n  \
            saltus basins --eta 2.41 --z -6:6:101 --zdot -6:6:101 --plot basins.png\n  \
            saltus basins --scenario examples/scenarios/grandstand.toml --slice z1,w --i-range -4:0:41 --j-range -0.6:0:31 --json",
        allow_negative_numbers = true
    )]
    Basins(BasinsArgs),
    /// Regenerate the paper's figures and tabulate its numbers against saltus's.
    #[command(
        after_help = "Examples:\n  saltus reproduce --out saltus-reproduce\n  saltus reproduce --study resonance --out saltus-resonance"
    )]
    Reproduce(ReproduceArgs),
    /// The closed-form grazing amplitude eta_g(Omega, gamma) below which bobbing never leaves the floor.
    #[command(
        name = "grazing-eta",
        after_help = "Example:\n  saltus grazing-eta --omega 0.9 --gamma 0.1 --json\n\n\
            The old name `saltus grazing` is accepted with a warning.",
        allow_negative_numbers = true
    )]
    GrazingEta(GrazingArgs),
    /// The actuator amplitude that gives a person a target jump on a rigid floor.
    #[command(
        after_help = "Examples:\n  \
            saltus calibrate --rate-hz 2 --contact-ratio 0.34       jumping at 2 Hz, in the air 2/3 of the time\n  \
            saltus calibrate --rate-hz 2 --person-damping 0.25 --jump-height-mm 80 --json\n  \
            saltus calibrate --rate-hz 2 --dlfs 1.8,1.3",
        allow_negative_numbers = true
    )]
    Calibrate(CalibrateArgs),
    /// An engineer's assessment of a scenario: modes, vibration against design limits, DLFs.
    #[command(
        after_help = "Examples:\n  \
            saltus assess examples/scenarios/grandstand.toml --out assessment\n  \
            saltus assess examples/scenarios/grandstand.toml --limit wddot_wb_rms1s_max_m_s2=0.74 --json\n  \
            saltus assess examples/scenarios/grandstand.toml --sweep rate_hz:1.5:3.5:201 --out sweep",
        allow_negative_numbers = true
    )]
    Assess(AssessArgs),
    /// An interactive page in the browser: drag a parameter and watch the exact answer follow.
    #[command(after_help = "Examples:\n  \
            saltus explore                                               the paper's model\n  \
            saltus explore examples/scenarios/grandstand.toml --port 8080\n\n\
            The server listens on 127.0.0.1 (this machine only) unless --bind says otherwise, \
            prints its address and opens it in a browser where one can be started (a display \
            is set). The page works offline. Downloads are also written to --out. Stop it with \
            Ctrl-C.")]
    Explore(ExploreArgs),
}

#[derive(Debug, Args)]
pub struct ExploreArgs {
    /// A scenario file (TOML, docs/scenario.md) to explore beside the paper's model.
    pub scenario: Option<PathBuf>,
    /// The port (a free one is chosen if not given).
    #[arg(long)]
    pub port: Option<u16>,
    /// The address to listen on: 127.0.0.1 (this machine only) by default; 0.0.0.0 for every
    /// interface.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// The directory downloads are also written to.
    #[arg(long, default_value = "saltus-explore")]
    pub out: PathBuf,
    /// Do not open a browser.
    #[arg(long)]
    pub no_open: bool,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Damping ratio gamma of the person (>= 0).
    #[arg(long, default_value_t = 0.1)]
    pub gamma: f64,
    /// Frequency ratio Omega = forcing frequency / person's natural frequency (> 0).
    #[arg(long, default_value_t = 0.9)]
    pub omega: f64,
    /// Floor amplitude eta, in units of the static deflection y_s = g / omega^2 (>= 0).
    #[arg(long)]
    pub eta: f64,
}

/// The parameters that a sweep, a continuation or a map does not vary (2-D model; a scenario
/// gives its own).
#[derive(Debug, Args)]
pub struct BaseArgs {
    /// Damping ratio gamma (unless varied).
    #[arg(long, default_value_t = 0.1, conflicts_with_all = ["scenario", "one_group"])]
    pub gamma: f64,
    /// Frequency ratio Omega (unless varied).
    #[arg(long, default_value_t = 0.9, conflicts_with_all = ["scenario", "one_group"])]
    pub omega: f64,
    /// Floor amplitude eta (unless varied).
    #[arg(long, default_value_t = 1.0, conflicts_with_all = ["scenario", "one_group"])]
    pub eta: f64,
}

/// The 2-D model's flags of a command that also takes `--scenario` (then `--eta` is not
/// required, and none of them may be given).
#[derive(Debug, Args)]
pub struct ModelOrScenarioArgs {
    /// Damping ratio gamma of the person (>= 0).
    #[arg(long, default_value_t = 0.1, conflicts_with_all = ["scenario", "one_group"])]
    pub gamma: f64,
    /// Frequency ratio Omega = forcing frequency / person's natural frequency (> 0).
    #[arg(long, default_value_t = 0.9, conflicts_with_all = ["scenario", "one_group"])]
    pub omega: f64,
    /// Floor amplitude eta, in units of the static deflection y_s = g / omega^2 (>= 0).
    #[arg(
        long,
        required_unless_present_any = ["scenario", "one_group"],
        conflicts_with_all = ["scenario", "one_group"]
    )]
    pub eta: Option<f64>,
}

impl ModelOrScenarioArgs {
    /// `--eta`, which clap requires without `--scenario` (NaN, rejected by validation, if not).
    pub fn eta(&self) -> f64 {
        self.eta.unwrap_or(f64::NAN)
    }
}

impl BaseArgs {
    /// As parameters, unvalidated (the varied one is overwritten before use).
    pub fn params(&self) -> saltus::models::jumper_floor::model::Params {
        saltus::models::jumper_floor::model::Params {
            gamma: self.gamma,
            omega: self.omega,
            eta: self.eta,
        }
    }
}

/// [`ModelArgs`] for `simulate`, where `--eta` is not needed by the coupled model (a scenario
/// file or the one-group flags).
#[derive(Debug, Args)]
pub struct SimulateModelArgs {
    /// Damping ratio gamma of the person (>= 0).
    #[arg(long, default_value_t = 0.1)]
    pub gamma: f64,
    /// Frequency ratio Omega = forcing frequency / person's natural frequency (> 0).
    #[arg(long, default_value_t = 0.9)]
    pub omega: f64,
    /// Floor amplitude eta, in units of the static deflection y_s = g / omega^2 (>= 0).
    #[arg(long, required_unless_present_any = crate::scenario_cmds::COUPLED_FLAGS)]
    pub eta: Option<f64>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub model: SimulateModelArgs,
    /// The coupled model: a scenario file or the one-group flags.
    #[command(flatten)]
    pub coupled: crate::scenario_cmds::CoupledArgs,
    /// Forcing periods simulated and discarded before the kept ones [default: 200; with
    /// --scenario, the file's [run] table].
    #[arg(long)]
    pub transient: Option<u64>,
    /// Forcing periods kept [default: 100; with --scenario, the file's].
    #[arg(long)]
    pub periods: Option<u64>,
    /// Dense samples per kept period, from the closed form [default: 64; with --scenario, the
    /// file's].
    #[arg(long, value_name = "N", conflicts_with = "samples")]
    pub samples_per_period: Option<u32>,
    /// The old spelling of --samples-per-period (deprecated; prints a warning).
    #[arg(long, value_name = "N", hide = true)]
    pub samples: Option<u32>,
    /// The initial state at tau = 0, every component, comma-separated: z,zdot for the paper's
    /// model [default: at rest, -1,0]; with --scenario, the scenario's state names [default:
    /// the file's [initial] state].
    #[arg(long, value_name = "X1,...", value_parser = parse_list, allow_hyphen_values = true)]
    pub initial: Option<StateList>,
    /// The old spelling of --initial's z (deprecated; prints a warning).
    #[arg(long, requires = "zdot0", hide = true, allow_hyphen_values = true)]
    pub z0: Option<f64>,
    /// The old spelling of --initial's zdot (deprecated; prints a warning).
    #[arg(long, requires = "z0", hide = true, allow_hyphen_values = true)]
    pub zdot0: Option<f64>,
    /// Write the run: its dense samples to run.csv or run.parquet, or everything to run.json
    /// (the --json report under "summary", and the tables samples, events, periods and
    /// poincare, one array per column).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the event log (tau, cycles, group, kind, z, zdot; with --si also t_s, z_mm,
    /// zdot_m_s) as CSV or Parquet.
    #[arg(long, value_name = "FILE")]
    pub events: Option<PathBuf>,
    /// Print a JSON summary on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also report in SI units (lengths in mm, accelerations in m/s^2 and %g, forces in N).
    #[arg(long)]
    pub si: bool,
    /// Person's natural frequency in Hz (units layer).
    #[arg(long, default_value_t = 3.0)]
    pub person_hz: f64,
    /// The old spelling of --mass-kg (deprecated; prints a warning).
    #[arg(long, value_name = "KG", hide = true, conflicts_with = "mass_kg")]
    pub mass: Option<f64>,
    /// Gravitational acceleration in m/s^2 (units layer).
    #[arg(long = "gravity-m-s2", default_value_t = saltus::engineering::units::STANDARD_GRAVITY)]
    pub g: f64,
    /// Admissibility: smallest contact force f (compression is negative).
    #[arg(long, default_value_t = -5.0)]
    pub f_limit: f64,
    /// Admissibility: smallest leg compression z.
    #[arg(long, default_value_t = -12.8)]
    pub z_limit: f64,
    /// Tolerance of the periodicity test on the Poincare points.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
}

/// One line on stderr for a flag given by its old spelling (docs/conventions.md: old names
/// stay accepted for one release, with a deprecation notice).
pub fn deprecated(old: &str, new: &str) {
    eprintln!("saltus: warning: --{old} is deprecated, use --{new}");
}

impl SimulateArgs {
    /// `--samples-per-period`, or its old spelling `--samples` (with a warning).
    pub fn samples_per_period(&self) -> Option<u32> {
        if self.samples.is_some() {
            deprecated("samples", "samples-per-period");
        }
        self.samples_per_period.or(self.samples)
    }

    /// The person's mass in kg, `m`: `--mass-kg`, or its old spelling `--mass` (with a warning),
    /// 80 by default. It is the units layer's mass of the paper's model and the one group's
    /// mass of the coupled model alike.
    pub fn mass_kg(&self) -> f64 {
        if self.mass.is_some() {
            deprecated("mass", "mass-kg");
        }
        self.coupled
            .mass_kg
            .or(self.mass)
            .unwrap_or(saltus::engineering::scenario::OneGroup::default().mass_kg)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DirectionArg {
    Up,
    Down,
    Both,
}

/// The fixed transient of a sweep, the paper's: also the fixed part of `--transient auto`.
pub const SWEEP_TRANSIENT: u64 = 200;

/// A sweep's transient: a number of periods, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransientArg {
    /// That many periods.
    Fixed(u64),
    /// [`SWEEP_TRANSIENT`] periods, then on until the motion has settled, up to a cap.
    Auto,
}

fn parse_transient(s: &str) -> Result<TransientArg, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("auto") {
        Ok(TransientArg::Auto)
    } else {
        t.parse::<u64>()
            .map(TransientArg::Fixed)
            .map_err(|_| format!("'{s}' is neither a number of periods nor 'auto'"))
    }
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The swept parameter: eta, omega or gamma; with --scenario any of the coupled model's
    /// (beta, mu, groups[2].r, ...) or rate_hz (alias jump_hz), structure_hz, structure_damping.
    #[arg(long)]
    pub param: String,
    /// Sweep the coupled model of this scenario file (TOML, docs/scenario.md) instead of the
    /// paper's 2-D model.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    /// First value.
    #[arg(long = "start", value_name = "START")]
    pub from: f64,
    /// Last value.
    #[arg(long = "stop", value_name = "STOP")]
    pub to: f64,
    /// Number of values, both ends included.
    #[arg(long)]
    pub steps: usize,
    /// Sweep up, down, or both (independently, in parallel).
    #[arg(long, value_enum, default_value = "up")]
    pub direction: DirectionArg,
    /// Periods discarded at each value (the paper's 200), or `auto`: 200, then on in windows of
    /// --periods periods until the Poincare points have converged onto a periodic sequence or the
    /// largest Lyapunov estimate of a chaotic motion has settled, up to --transient-cap.
    #[arg(long, default_value = "200", value_parser = parse_transient, value_name = "N|auto")]
    pub transient: TransientArg,
    /// With --transient auto: most transient periods per value [default: 20000].
    #[arg(long, value_name = "N")]
    pub transient_cap: Option<u64>,
    /// Periods kept at each value.
    #[arg(long = "periods", default_value_t = 100)]
    pub keep: u64,
    #[command(flatten)]
    pub base: BaseArgs,
    /// Write every Poincare point with its value's statistics as CSV.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the bifurcation diagram (.png or .svg).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "one_group"])]
    pub plot: Option<PathBuf>,
    /// Print a JSON summary (points and transitions) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Admissibility: smallest contact force f.
    #[arg(long, default_value_t = -5.0, conflicts_with_all = ["scenario", "one_group"])]
    pub f_limit: f64,
    /// Admissibility: smallest leg compression z.
    #[arg(long, default_value_t = -12.8, conflicts_with_all = ["scenario", "one_group"])]
    pub z_limit: f64,
    /// Tolerance of the periodicity test.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
}

/// A full state, comma-separated.
#[derive(Debug, Clone, PartialEq)]
pub struct StateList(pub Vec<f64>);

fn parse_list(s: &str) -> Result<StateList, String> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{v}' is not a number"))
        })
        .collect::<Result<Vec<f64>, String>>()
        .map(StateList)
}

#[derive(Debug, Args)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub model: ModelOrScenarioArgs,
    /// Analyse the coupled model of this scenario file (TOML, docs/scenario.md) instead of the
    /// paper's 2-D model.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    /// Period in forcing cycles.
    #[arg(long, default_value_t = 1)]
    pub period: u32,
    /// The Newton start, every state component at tau = 0, comma-separated: z,zdot for the
    /// paper's model (default: a point of the simulated attractor; with --scenario, the
    /// Poincare point after the scenario's transient from its initial state).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub guess: Option<StateList>,
    /// Most Newton iterations.
    #[arg(long, default_value_t = 50)]
    pub max_iter: u32,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ContinueArgs {
    /// The continuation parameter: eta, omega or gamma; with --scenario any of the coupled
    /// model's or jump_hz, rate_hz, structure_hz, structure_damping.
    #[arg(long)]
    pub param: String,
    /// Analyse the coupled model of this scenario file (TOML, docs/scenario.md) instead of the
    /// paper's 2-D model.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    /// Start of the range (the branch starts here).
    #[arg(long = "start", value_name = "START")]
    pub from: f64,
    /// End of the range.
    #[arg(long = "stop", value_name = "STOP")]
    pub to: f64,
    /// Period of the starting orbit.
    #[arg(long, default_value_t = 1)]
    pub period: u32,
    /// The starting orbit's Newton start, every state component at tau = 0, comma-separated:
    /// z,zdot for the paper's model (default: a point of the simulated attractor; with
    /// --scenario, the Poincare point after the scenario's transient from its initial state).
    #[arg(long, value_parser = parse_list, allow_hyphen_values = true)]
    pub guess: Option<StateList>,
    #[command(flatten)]
    pub base: BaseArgs,
    /// Largest arclength step.
    #[arg(long, default_value_t = 0.05)]
    pub max_step: f64,
    /// Period doublings to follow onto the doubled branches, recursively.
    #[arg(long, default_value_t = 3)]
    pub switch_depth: u32,
    /// Write the branches as CSV.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the branches over a brute-force sweep (.png or .svg).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "one_group"])]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `param:start:stop:n`
fn parse_axis(s: &str) -> Result<(String, f64, f64, usize), String> {
    let f: Vec<&str> = s.split(':').collect();
    if f.len() != 4 {
        return Err(format!("'{s}' is not of the form param:start:stop:n"));
    }
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("'{v}' is not a number"))
    };
    let n = f[3]
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("'{}' is not a count", f[3]))?;
    Ok((f[0].to_string(), num(f[1])?, num(f[2])?, n))
}

/// `start:stop:n`
fn parse_range(s: &str) -> Result<(f64, f64, usize), String> {
    let f: Vec<&str> = s.split(':').collect();
    if f.len() != 3 {
        return Err(format!("'{s}' is not of the form start:stop:n"));
    }
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("'{v}' is not a number"))
    };
    let n = f[2]
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("'{}' is not a count", f[2]))?;
    Ok((num(f[0])?, num(f[1])?, n))
}

#[derive(Debug, Args)]
pub struct LyapunovArgs {
    #[command(flatten)]
    pub model: ModelOrScenarioArgs,
    /// Analyse the coupled model of this scenario file (TOML, docs/scenario.md) instead of the
    /// paper's 2-D model.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    /// Periods discarded first.
    #[arg(long, default_value_t = 1000)]
    pub transient: u64,
    /// Periods averaged over.
    #[arg(long, default_value_t = 10000)]
    pub periods: u64,
    /// The initial state at tau = 0, every component, comma-separated: z,zdot for the paper's
    /// model [default: at rest, -1,0]; with --scenario, the scenario's state names [default:
    /// the file's [initial] state].
    #[arg(long, value_name = "X1,...", value_parser = parse_list, allow_hyphen_values = true)]
    pub initial: Option<StateList>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct MapArgs {
    /// Horizontal axis, param:start:stop:n (continued along it)
    #[arg(long = "x-axis", value_parser = parse_axis, allow_hyphen_values = true)]
    pub x: (String, f64, f64, usize),
    /// Vertical axis, param:start:stop:n (one row per value).
    #[arg(long = "y-axis", value_parser = parse_axis, allow_hyphen_values = true)]
    pub y: (String, f64, f64, usize),
    /// Map the coupled model of this scenario file; the axes may name any of its parameters or
    /// jump_hz, rate_hz, structure_hz, structure_damping.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    #[command(flatten)]
    pub base: BaseArgs,
    /// Periods discarded at each point.
    #[arg(long, default_value_t = 200)]
    pub transient: u64,
    /// Periods kept at each point.
    #[arg(long = "periods", default_value_t = 100)]
    pub keep: u64,
    /// Start every point from rest instead of continuing along the row.
    #[arg(long)]
    pub fresh: bool,
    /// Compute shard K of N (contiguous blocks of rows).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Write the map (or shard): .csv (a plain CSV, with the header line that identifies the run
    /// and the data's checksum in the sidecar FILE.json) or .parquet (both in its metadata).
    /// Without it the CSV goes to stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the map (.png or .svg).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "one_group"])]
    pub plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' files (.csv with its sidecar .csv.json, or .parquet): each checked against
    /// its checksum, all of one run (the first field that differs is named).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// The merged map.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct BasinsArgs {
    #[command(flatten)]
    pub model: ModelOrScenarioArgs,
    /// Basins of the coupled model of this scenario file, on a slice of its state (--slice; the
    /// other components at the scenario's initial state).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub one_group: crate::scenario_cmds::OneGroupArgs,
    /// The two state components varied, I,J, by name (z1,w) or 0-based index [default for the
    /// paper's model: z,zdot; a scenario needs it].
    #[arg(long, value_name = "I,J")]
    pub slice: Option<String>,
    /// The range of component I, start:stop:n (along a row).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true, required = true)]
    pub i_range: (f64, f64, usize),
    /// The range of component J, start:stop:n (one row per value).
    #[arg(long, value_parser = parse_range, allow_hyphen_values = true, required = true)]
    pub j_range: (f64, f64, usize),
    /// Periods discarded.
    #[arg(long, default_value_t = 300)]
    pub transient: u64,
    /// Periods kept to identify the attractor.
    #[arg(long = "periods", default_value_t = 200)]
    pub keep: u64,
    /// Draw the basins (.png or .svg).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "one_group"])]
    pub plot: Option<PathBuf>,
    /// Write the attractor of every initial condition, one row each (.csv or .parquet).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print JSON (the grid, the attractors and the attractor of every cell).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Directory for the figures and report.md [default: saltus-reproduce, or saltus-resonance
    /// with --study resonance].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// What to reproduce: the paper's figures, or the resonance study of issue 13.
    #[arg(long, value_enum, default_value_t = Study::Paper)]
    pub study: Study,
    /// With --study resonance: the small configuration of the tests (one structure, seconds).
    #[arg(long, requires = "study")]
    pub reduced: bool,
}

/// What `saltus reproduce` reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Study {
    /// The paper's figures and numbers.
    Paper,
    /// Can a person jump periodically at the structure's natural frequency?
    Resonance,
}

/// Arguments of `saltus calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The person's natural frequency, Hz (legs with bent knees: about 3).
    #[arg(long, default_value_t = 3.0)]
    pub person_hz: f64,
    /// The leg's damping ratio gamma.
    #[arg(long = "person-damping", default_value_t = 0.1)]
    pub damping: f64,
    /// The jumping rate, Hz.
    #[arg(long)]
    pub rate_hz: f64,
    /// Target contact ratio alpha, in (0, 1) (1/3 for normal jumping).
    #[arg(long)]
    pub contact_ratio: Option<f64>,
    /// Target jump height of the centre of mass above standing, mm.
    #[arg(long)]
    pub jump_height_mm: Option<f64>,
    /// Target DLFs r1,r2,... in body weights (least squares).
    #[arg(long, value_delimiter = ',')]
    pub dlfs: Option<Vec<f64>>,
    /// Gravitational acceleration, m/s^2.
    #[arg(long = "gravity-m-s2", default_value_t = saltus::engineering::units::STANDARD_GRAVITY)]
    pub g: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GrazingArgs {
    /// Frequency ratio Omega (> 0).
    #[arg(long)]
    pub omega: f64,
    /// Damping ratio gamma (>= 0).
    #[arg(long, default_value_t = 0.1)]
    pub gamma: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `saltus assess`.
#[derive(Debug, Args)]
pub struct AssessArgs {
    /// The scenario file (TOML, SI units; docs/scenario.md).
    pub scenario: PathBuf,
    /// Directory for report.md, assessment.json, time_history.csv and the figure (for a sweep:
    /// report.md, sweep.json, sweep.csv and its figure).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The assessed window after the scenario's transient, s.
    #[arg(long, default_value_t = 60.0)]
    pub duration_s: f64,
    /// Time the weighting filters run before the window, s (cut to the transient).
    #[arg(long, default_value_t = 10.0)]
    pub lead_s: f64,
    /// Sample rate of the acceleration, Hz (at least 800, for the weighting filters).
    #[arg(long, default_value_t = 1000.0)]
    pub sample_rate_hz: f64,
    /// Set a limit: KEY=VALUE, the key the name of the value it bounds (wddot_wb_rms1s_max_m_s2,
    /// wddot_absmax_pct_g, structure_hz, f_min = -5 body weights); repeatable. The old keys
    /// rms_1s_wb, peak_accel_pct_g, empty_hz and peak_force_bw (= -f_min) are accepted with a
    /// warning.
    #[arg(long = "limit", value_name = "KEY=VALUE")]
    pub limits: Vec<String>,
    /// Sweep a parameter: NAME:FROM:TO:N (jump_hz, structure_hz, structure_damping, or any model
    /// parameter such as mu or beta).
    #[arg(long, value_name = "NAME:FROM:TO:N")]
    pub sweep: Option<String>,
    /// Figure format of the figures in --out: svg or png.
    #[arg(long, default_value = "svg", value_parser = ["svg", "png"])]
    pub figure: String,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}
