//! The names of the Parquet columns that the commands write and `drillsweep plot` reads
//! back, one constant per name: the writers (`row.rs`, `lobes.rs`, `frontier.rs`,
//! `orbits/table.rs`, `io/trajectory.rs`) build their schemas from them and the plot
//! crate looks its columns up by them, so that a name is written once. The names are a
//! contract (docs/columns.md describes every column of every file kind).

// Shared by several kinds of file.
/// `omega0`: the top-drive speed Omega0 (rad/s); sweep, lobes, frontier and orbits files.
pub const OMEGA0: &str = "omega0";
/// `w0`: the weight on bit W0 (N); sweep, lobes and orbits files.
pub const W0: &str = "w0";
/// `modes`: the number N of Galerkin modes (-); sweep, lobes and frontier files.
pub const MODES: &str = "modes";
/// `kind`: the kind of a lobes row (`hopf`, `double_hopf`).
pub const KIND: &str = "kind";
/// `criticality`: `subcritical`, `supercritical` or `degenerate`; lobes and orbits
/// files.
pub const CRITICALITY: &str = "criticality";

// Sweep files.
/// `status`: the status of a sweep row (`ok`, `invalid_params`, `failed`).
pub const STATUS: &str = "status";
/// `stable`: the certified stability verdict of a sweep row, or an orbit's stability.
pub const STABLE: &str = "stable";
/// `spectral_abscissa`: the largest real part of the verified roots (1/s).
pub const SPECTRAL_ABSCISSA: &str = "spectral_abscissa";
/// `rightmost_re`: the real part of the rightmost verified root (1/s).
pub const RIGHTMOST_RE: &str = "rightmost_re";
/// `rightmost_error`: the rightmost Galerkin root's distance to the exact root (1/s).
pub const RIGHTMOST_ERROR: &str = "rightmost_error";
/// `outcome`: what came first in a run (`bounce_first`, `stick_first`, `none`, ...).
pub const OUTCOME: &str = "outcome";
/// `severity`: the stick-slip severity over the analysis window (-).
pub const SEVERITY: &str = "severity";
/// `regime`: the long-run regime over the analysis window.
pub const REGIME: &str = "regime";

// Lobes files.
/// `omega`: the Hopf frequency omega* (rad/s).
pub const OMEGA: &str = "omega";
/// `direction`: `destabilising` or `stabilising` in increasing W0.
pub const DIRECTION: &str = "direction";
/// `lobe`: the lobe a Hopf point lies on (-).
pub const LOBE: &str = "lobe";
/// `piece`: the continuous piece of its lobe in the window (-).
pub const PIECE: &str = "piece";
/// `on_boundary`: whether the Hopf point lies on the stability boundary.
pub const ON_BOUNDARY: &str = "on_boundary";

// Frontier files.
/// `w0_low`: the lower end of a frontier bracket (N).
pub const W0_LOW: &str = "w0_low";
/// `w0_high`: the upper end of a frontier bracket (N).
pub const W0_HIGH: &str = "w0_high";
/// `outcome_low`: the first event at `w0_low`.
pub const OUTCOME_LOW: &str = "outcome_low";
/// `outcome_high`: the first event at `w0_high`.
pub const OUTCOME_HIGH: &str = "outcome_high";

// Orbits files.
/// `branch`: the branch an orbit belongs to (-).
pub const BRANCH: &str = "branch";
/// `special`: the special point an orbit is (`hopf`, `fold`, `grazing`, ...), if any.
pub const SPECIAL: &str = "special";
/// `hopf_on_boundary`: whether the branch's Hopf point lies on the stability boundary.
pub const HOPF_ON_BOUNDARY: &str = "hopf_on_boundary";
/// `amp_w`: half of max - min of the bit-speed deviation `w` over the orbit (rad/s).
pub const AMP_W: &str = "amp_w";
/// `amp_x`: half of max - min of the axial position `x` over the orbit (m).
pub const AMP_X: &str = "amp_x";
/// `period`: the orbit's period (s).
pub const PERIOD: &str = "period";
/// `min_chip`: the least chip over the orbit, over the chip per blade c0 (-).
pub const MIN_CHIP: &str = "min_chip";
/// `min_speed`: the least bit speed over the orbit, over Omega0 (-).
pub const MIN_SPEED: &str = "min_speed";
/// `floquet_max`: the largest modulus of the nontrivial Floquet multipliers (-).
pub const FLOQUET_MAX: &str = "floquet_max";
/// Orbits file of a branch in a parameter other than W0: the parameter's name.
pub const PARAMETER: &str = "parameter";
/// Orbits file of a branch in a parameter other than W0: the row's value of it (its
/// unit).
pub const VALUE: &str = "value";

// Trajectory files.
/// `t`: time (s).
pub const T: &str = "t";
/// `v`: the axial speed (m/s).
pub const V: &str = "v";
/// `phase`: `cutting`, `interrupted` or `stick`.
pub const PHASE: &str = "phase";
/// `chip`: the chip `a1 + x`, 0 off the rock (m).
pub const CHIP: &str = "chip";
/// `bit_speed`: the bit speed `Omega0 + w` (rad/s).
pub const BIT_SPEED: &str = "bit_speed";
