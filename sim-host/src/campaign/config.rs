//! The campaign file (TOML): a base scenario, the laws to fly, and the dispersions of any
//! scenario key, each drawn per run from the run's own seed.

use std::path::{Path, PathBuf};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use sim_core::scenario::{keys, Scenario};

use crate::error::CampaignError;

/// A distribution of one key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Distribution1 {
    /// `mean + sigma w`, `w` standard normal; `mean` defaults to the base value.
    /// Truncated to `[min, max]` by rejection when given.
    Normal {
        /// Scenario key, e.g. `plant.params.target_mass` or `sensors.noise[3]`; `[*]`
        /// addresses every element of an array with one draw.
        key: String,
        /// Mean (default: the base scenario's value).
        mean: Option<f64>,
        /// Standard deviation.
        sigma: f64,
        /// Lower truncation.
        min: Option<f64>,
        /// Upper truncation.
        max: Option<f64>,
    },
    /// Uniform on `[min, max)`.
    Uniform {
        /// Scenario key.
        key: String,
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// `exp(U[ln min, ln max))`: uniform in decades (noise levels, bandwidths).
    LogUniform {
        /// Scenario key.
        key: String,
        /// Lower end (> 0).
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// One of `values`, with `weights` (default equal).
    Discrete {
        /// Scenario key.
        key: String,
        /// The values.
        values: Vec<f64>,
        /// Relative weights (same length as `values`).
        weights: Option<Vec<f64>>,
    },
}

/// Largest number of rejections of a truncated normal before the campaign refuses it.
const MAX_REJECTIONS: u32 = 10_000;

impl Distribution1 {
    /// The scenario key.
    pub fn key(&self) -> &str {
        match self {
            Self::Normal { key, .. }
            | Self::Uniform { key, .. }
            | Self::LogUniform { key, .. }
            | Self::Discrete { key, .. } => key,
        }
    }

    fn check(&self) -> Result<(), CampaignError> {
        let key = self.key();
        let bad = |problem: &'static str| {
            Err(CampaignError::Dispersion {
                key: key.to_owned(),
                problem,
            })
        };
        match self {
            Self::Normal {
                mean,
                sigma,
                min,
                max,
                ..
            } => {
                if !(sigma.is_finite() && *sigma >= 0.0) || mean.is_some_and(|m| !m.is_finite()) {
                    return bad("sigma must be finite and >= 0, mean finite");
                }
                // Ten sigma either side must still be a number (the draw is `mean + sigma w`).
                if !(mean.unwrap_or(0.0).abs() + 10.0 * sigma).is_finite() {
                    return bad("|mean| + 10 sigma overflows");
                }
                if let (Some(a), Some(b)) = (min, max) {
                    if !(a < b) {
                        return bad("min must be < max");
                    }
                }
            }
            Self::Uniform { min, max, .. } => {
                // The draw is `min + (max - min) u`: the width must be a number too.
                if !(min.is_finite() && max.is_finite() && min < max && (max - min).is_finite()) {
                    return bad("min < max, both finite, and max - min finite");
                }
            }
            Self::LogUniform { min, max, .. } => {
                if !(min.is_finite() && max.is_finite() && *min > 0.0 && min < max) {
                    return bad("0 < min < max, both finite");
                }
            }
            Self::Discrete {
                values, weights, ..
            } => {
                if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
                    return bad("values must be a non-empty list of finite numbers");
                }
                if let Some(w) = weights {
                    if w.len() != values.len()
                        || w.iter().any(|x| !(x.is_finite() && *x >= 0.0))
                        || !(w.iter().sum::<f64>() > 0.0)
                        || !w.iter().sum::<f64>().is_finite()
                    {
                        return bad(
                            "weights: one per value, >= 0, not all zero, with a finite sum",
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// One draw; `base` is the key's value in the base scenario. A draw that is not a
    /// finite number (a normal of huge mean and sigma) is refused naming the key.
    pub fn draw(&self, rng: &mut StdRng, base: f64) -> Result<f64, CampaignError> {
        let v = self.draw_any(rng, base)?;
        if !v.is_finite() {
            return Err(CampaignError::NotFinite {
                key: self.key().to_owned(),
                value: v,
            });
        }
        Ok(v)
    }

    fn draw_any(&self, rng: &mut StdRng, base: f64) -> Result<f64, CampaignError> {
        Ok(match self {
            Self::Normal {
                mean,
                sigma,
                min,
                max,
                ..
            } => {
                let m = mean.unwrap_or(base);
                let lo = min.unwrap_or(f64::NEG_INFINITY);
                let hi = max.unwrap_or(f64::INFINITY);
                let mut n = 0;
                loop {
                    let w: f64 = StandardNormal.sample(rng);
                    let v = m + sigma * w;
                    if v >= lo && v <= hi {
                        break v;
                    }
                    n += 1;
                    if n > MAX_REJECTIONS {
                        return Err(CampaignError::NoMass {
                            what: format!("dispersion `{}` [{lo}, {hi}]", self.key()),
                        });
                    }
                }
            }
            Self::Uniform { min, max, .. } => rng.random_range(*min..*max),
            Self::LogUniform { min, max, .. } => rng.random_range(min.ln()..max.ln()).exp(),
            Self::Discrete {
                values, weights, ..
            } => {
                let total: f64 = weights
                    .as_ref()
                    .map_or(values.len() as f64, |w| w.iter().sum());
                let mut u = rng.random_range(0.0..total);
                let mut pick = values[values.len() - 1];
                for (i, v) in values.iter().enumerate() {
                    let w = weights.as_ref().map_or(1.0, |w| w[i]);
                    if u < w {
                        pick = *v;
                        break;
                    }
                    u -= w;
                }
                pick
            }
        })
    }
}

/// Normal dispersions of several keys drawn together: `x = mean + diag(sigma) L w`, with
/// `L L^T = correlation` (Cholesky) and `w` standard normal, so that `x_i` has standard
/// deviation `sigma_i` and `corr(x_i, x_j) = correlation[i][j]`; truncated to the box
/// `[min, max]` by rejecting the whole draw (which keeps the correlation structure inside
/// the box).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Correlated {
    /// Scenario keys (`[*]` allowed, as for a single dispersion).
    pub keys: Vec<String>,
    /// Means (default: the base scenario's values).
    pub mean: Option<Vec<f64>>,
    /// Standard deviations.
    pub sigma: Vec<f64>,
    /// Correlation matrix: symmetric, unit diagonal, positive definite.
    pub correlation: Vec<Vec<f64>>,
    /// Lower truncation per key.
    pub min: Option<Vec<f64>>,
    /// Upper truncation per key.
    pub max: Option<Vec<f64>>,
}

impl Correlated {
    fn name(&self) -> String {
        format!("correlated group [{}]", self.keys.join(", "))
    }

    /// The Cholesky factor of the correlation matrix, after checking the group.
    fn factor(&self) -> Result<nalgebra::DMatrix<f64>, CampaignError> {
        let n = self.keys.len();
        let bad = |problem: &'static str| {
            Err(CampaignError::Group {
                keys: self.keys.clone(),
                problem,
            })
        };
        if n < 2 {
            return bad("a group needs at least two keys");
        }
        let len_ok = |v: &Option<Vec<f64>>| v.as_ref().is_none_or(|v| v.len() == n);
        if self.sigma.len() != n || !len_ok(&self.mean) || !len_ok(&self.min) || !len_ok(&self.max)
        {
            return bad("`sigma` (and `mean`, `min`, `max` if given) need one value per key");
        }
        if self.sigma.iter().any(|s| !(s.is_finite() && *s >= 0.0))
            || self.mean.iter().flatten().any(|m| !m.is_finite())
        {
            return bad("sigma must be finite and >= 0, mean finite");
        }
        let lo = self
            .min
            .clone()
            .unwrap_or_else(|| vec![f64::NEG_INFINITY; n]);
        let hi = self.max.clone().unwrap_or_else(|| vec![f64::INFINITY; n]);
        if lo.iter().zip(&hi).any(|(a, b)| !(a < b)) {
            return bad("min must be < max for every key");
        }
        if self.correlation.len() != n || self.correlation.iter().any(|r| r.len() != n) {
            return bad("`correlation` must be an n x n matrix, n = the number of keys");
        }
        let c = nalgebra::DMatrix::from_fn(n, n, |i, j| self.correlation[i][j]);
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (c[(i, j)], c[(j, i)]);
                if !(a.is_finite() && a == b && a.abs() <= 1.0) || (i == j && a != 1.0) {
                    return bad(
                        "`correlation` must be symmetric with a unit diagonal and |r| <= 1",
                    );
                }
            }
        }
        match c.cholesky() {
            Some(l) => Ok(l.unpack()),
            None => bad("`correlation` is not positive definite"),
        }
    }

    /// One draw of the group; `base` are the keys' values in the base scenario.
    pub fn draw(&self, rng: &mut StdRng, base: &[f64]) -> Result<Vec<f64>, CampaignError> {
        let l = self.factor()?;
        let n = self.keys.len();
        let mean = self.mean.clone().unwrap_or_else(|| base.to_vec());
        let inside = |x: &[f64]| {
            (0..n).all(|i| {
                self.min.as_ref().is_none_or(|m| x[i] >= m[i])
                    && self.max.as_ref().is_none_or(|m| x[i] <= m[i])
            })
        };
        for _ in 0..=MAX_REJECTIONS {
            let w: Vec<f64> = (0..n).map(|_| StandardNormal.sample(rng)).collect();
            let x: Vec<f64> = (0..n)
                .map(|i| mean[i] + self.sigma[i] * (0..=i).map(|k| l[(i, k)] * w[k]).sum::<f64>())
                .collect();
            if inside(&x) {
                return Ok(x);
            }
        }
        Err(CampaignError::NoMass { what: self.name() })
    }
}

/// The campaign file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// Name, for reports.
    pub name: String,
    /// Number of runs.
    pub runs: u64,
    /// Campaign seed: run `i` draws from `run_seed(seed, i)`.
    pub seed: u64,
    /// Laws to fly on every dispersed scenario: `ppc`, `pd`.
    #[serde(default = "default_laws")]
    pub controllers: Vec<String>,
    /// Base scenario file, relative to the campaign file; the built-in default when absent.
    pub base: Option<PathBuf>,
    /// Campaign files (relative to this one) whose dispersions, correlated groups and ties
    /// come before this file's own, in the order named (each may name its own; at most
    /// [`MAX_FROM_DEPTH`] files in a chain). Their other settings are not used. Resolved
    /// when loaded: an output's `campaign.toml` holds the whole lists.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dispersions_from: Vec<PathBuf>,
    /// Override of the simulated time (s).
    pub duration: Option<f64>,
    /// One-sided confidence of the bounds on the pass rates (e.g. 0.9).
    #[serde(default = "default_confidence")]
    pub confidence: f64,
    /// How many of the worst runs to replay for the overlaid trajectories.
    #[serde(default = "default_worst")]
    pub worst: usize,
    /// The dispersions.
    #[serde(default)]
    pub dispersion: Vec<Distribution1>,
    /// Groups of keys dispersed together with correlations (drawn after `dispersion`).
    #[serde(default)]
    pub correlated: Vec<Correlated>,
    /// Keys that take a dispersed key's value (applied after every draw): one rating seen
    /// by the plant and known to the controller.
    #[serde(default)]
    pub tie: Vec<Tie>,
}

/// `to` take the value `from` has in each run (`from` dispersed or not).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tie {
    /// The key whose value is copied (the first element for `[*]`).
    pub from: String,
    /// The keys that take it (`[*]` allowed); not dispersed themselves.
    pub to: Vec<String>,
}

fn default_laws() -> Vec<String> {
    vec!["ppc".into()]
}
fn default_confidence() -> f64 {
    0.9
}
fn default_worst() -> usize {
    5
}

/// The most runs a campaign flies (per law): every run's row is held until the summary
/// (a few hundred bytes each, so about 0.5 GB at the bound).
pub const MAX_RUNS: u64 = 1_000_000;

/// The most worst runs a campaign lists, replays and draws.
pub const MAX_WORST: usize = 1_000;

/// `1 <= runs <= MAX_RUNS`; `what` names the setting.
pub fn check_runs(what: &'static str, runs: u64) -> Result<(), CampaignError> {
    if (1..=MAX_RUNS).contains(&runs) {
        Ok(())
    } else {
        Err(CampaignError::Runs { what, runs })
    }
}

/// Most campaign files in a chain of `dispersions_from`.
pub const MAX_FROM_DEPTH: usize = 8;

/// `config` with the lists of the files its `dispersions_from` names (found in `dir`)
/// before its own, and `dispersions_from` emptied. `chain`: the files above, for cycles.
fn resolved(
    mut config: CampaignConfig,
    dir: &Path,
    chain: &mut Vec<PathBuf>,
) -> Result<CampaignConfig, CampaignError> {
    let (mut dispersion, mut correlated, mut tie) = (Vec::new(), Vec::new(), Vec::new());
    for name in std::mem::take(&mut config.dispersions_from) {
        let path = dir.join(&name);
        let within = |source| CampaignError::From {
            path: path.clone(),
            source: Box::new(source),
        };
        let canonical = path.canonicalize().map_err(|source| {
            within(CampaignError::Read {
                path: path.clone(),
                source,
            })
        })?;
        if chain.contains(&canonical) {
            return Err(CampaignError::FromCycle(path));
        }
        if chain.len() >= MAX_FROM_DEPTH {
            return Err(CampaignError::FromDepth(path));
        }
        let text = read_bounded(&path).map_err(within)?;
        let from: CampaignConfig = toml::from_str(&text)
            .map_err(CampaignError::Parse)
            .map_err(within)?;
        chain.push(canonical);
        let from = resolved(from, path.parent().unwrap_or(Path::new(".")), chain);
        chain.pop();
        let from = from?;
        dispersion.extend(from.dispersion);
        correlated.extend(from.correlated);
        tie.extend(from.tie);
    }
    dispersion.append(&mut config.dispersion);
    correlated.append(&mut config.correlated);
    tie.append(&mut config.tie);
    config.dispersion = dispersion;
    config.correlated = correlated;
    config.tie = tie;
    Ok(config)
}

/// The largest input file read (a campaign file, a scenario, a `base`): far above any
/// real one (the paper's scenario is about 12 kB), so that `/dev/zero` or a wrong file
/// is refused after 1 MiB, not read into memory whole.
pub const MAX_FILE_BYTES: u64 = sim_core::scenario::MAX_FILE_BYTES;

/// The seed of run `i` (SplitMix64 of the campaign seed and the index): the same run has
/// the same seed however the campaign is sliced.
pub fn run_seed(seed: u64, i: u64) -> u64 {
    let mut z = seed.wrapping_add(i.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A loaded, checked campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The file's contents.
    pub config: CampaignConfig,
    /// The base scenario.
    pub base: Scenario,
    /// The campaign file's text (copied into every output, so merge can check shards).
    pub text: String,
}

/// The key the campaign sets itself: every run's noise seed is its run seed.
const SEED_KEY: &str = "noise.seed";

/// The value of `key` in `tree` (the first element for `[*]`; `scenario::keys`).
pub fn get(tree: &mut toml::Value, key: &str) -> Result<f64, CampaignError> {
    Ok(keys::get(tree, key)?)
}

/// Sets `key` in `tree` (integers stay integers: rounded).
pub fn set(tree: &mut toml::Value, key: &str, value: f64) -> Result<(), CampaignError> {
    Ok(keys::set(tree, key, value)?)
}

/// The tree of a scenario.
pub fn tree(s: &Scenario) -> Result<toml::Value, CampaignError> {
    toml::Value::try_from(s).map_err(CampaignError::Tree)
}

impl Campaign {
    /// Reads a campaign file.
    pub fn load(path: &Path) -> Result<Self, CampaignError> {
        Self::load_with(path, &[])
    }

    /// Reads a campaign file; `sets` (`KEY=VALUE`) change its base scenario.
    pub fn load_with(path: &Path, sets: &[String]) -> Result<Self, CampaignError> {
        let text = read_bounded(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        // The file itself heads the chain: naming it again is a cycle.
        let chain = path.canonicalize().into_iter().collect();
        Self::parse(&text, dir, sets, chain)
    }

    /// Parses and checks a campaign file (`dir`: where a relative `base` is found).
    pub fn from_text(text: &str, dir: &Path) -> Result<Self, CampaignError> {
        Self::from_text_with(text, dir, &[])
    }

    /// [`Campaign::from_text`], with `sets` applied to the base scenario.
    pub fn from_text_with(text: &str, dir: &Path, sets: &[String]) -> Result<Self, CampaignError> {
        Self::parse(text, dir, sets, Vec::new())
    }

    /// [`Campaign::from_text_with`]; `chain`: the files `dispersions_from` may not name.
    fn parse(
        text: &str,
        dir: &Path,
        sets: &[String],
        mut chain: Vec<PathBuf>,
    ) -> Result<Self, CampaignError> {
        let config: CampaignConfig = toml::from_str(text).map_err(CampaignError::Parse)?;
        let config = resolved(config, dir, &mut chain)?;
        let base_file = config.base.as_ref().map(|p| dir.join(p));
        let mut base =
            Scenario::load_with(base_file.as_deref(), sets).map_err(CampaignError::Base)?;
        if let Some(d) = config.duration {
            base.duration = d;
        }
        base.validate().map_err(CampaignError::Base)?;
        check_runs("campaign: `runs`", config.runs)?;
        if config.worst > MAX_WORST {
            return Err(CampaignError::Worst(config.worst));
        }
        if !(config.confidence > 0.0 && config.confidence < 1.0) {
            return Err(CampaignError::Confidence(config.confidence));
        }
        if config.controllers.is_empty() {
            return Err(CampaignError::NoLaws);
        }
        for (i, c) in config.controllers.iter().enumerate() {
            super::law(c)?;
            if config.controllers[..i].contains(c) {
                // Flying a law twice would count every run twice (2n runs, overstated bounds).
                return Err(CampaignError::LawTwice(c.clone()));
            }
        }
        let mut t = tree(&base)?;
        for d in &config.dispersion {
            d.check()?;
            get(&mut t, d.key())?;
        }
        for g in &config.correlated {
            g.factor()?;
            for k in &g.keys {
                get(&mut t, k)?;
            }
        }
        for tie in &config.tie {
            get(&mut t, &tie.from)?;
            for k in &tie.to {
                get(&mut t, k)?;
            }
        }
        // One value dispersed twice, under any spelling (`[3]` and `[03]`, `[*]` and `[3]`):
        // the later draw would overwrite the earlier one, and runs.csv record a value that
        // never flew.
        let all: Vec<&str> = config
            .dispersion
            .iter()
            .map(Distribution1::key)
            .chain(
                config
                    .correlated
                    .iter()
                    .flat_map(|g| g.keys.iter().map(String::as_str)),
            )
            .chain(
                config
                    .tie
                    .iter()
                    .flat_map(|t| t.to.iter().map(String::as_str)),
            )
            .collect();
        let parsed = all
            .iter()
            .map(|k| keys::parse(k))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, a) in parsed.iter().enumerate() {
            if keys::canonical(a) == SEED_KEY {
                return Err(CampaignError::SeedDispersed(all[i].to_owned()));
            }
            if let Some(j) = parsed[..i].iter().position(|b| keys::overlap(a, b)) {
                return Err(CampaignError::Twice {
                    key: all[i].to_owned(),
                    also: all[j].to_owned(),
                });
            }
        }
        let campaign = Self {
            config,
            base,
            text: text.to_owned(),
        };
        // One draw to check that the dispersed scenarios are valid at all.
        campaign.scenario(0)?;
        Ok(campaign)
    }

    /// Every dispersed key, in draw order: the single dispersions, then each group's keys.
    pub fn keys(&self) -> Vec<String> {
        self.config
            .dispersion
            .iter()
            .map(|d| d.key().to_owned())
            .chain(self.config.correlated.iter().flat_map(|g| g.keys.clone()))
            .collect()
    }

    /// Run `i`: its seed, its dispersed values (in [`Campaign::keys`] order) and its scenario.
    /// The scenario's noise seed is the run's seed.
    pub fn scenario(&self, i: u64) -> Result<(u64, Vec<f64>, Scenario), CampaignError> {
        let seed = run_seed(self.config.seed, i);
        let mut rng = StdRng::seed_from_u64(seed);
        let mut t = tree(&self.base)?;
        let mut values = Vec::with_capacity(self.config.dispersion.len());
        for d in &self.config.dispersion {
            let base = get(&mut t, d.key())?;
            let v = d.draw(&mut rng, base)?;
            set(&mut t, d.key(), v)?;
            values.push(get(&mut t, d.key())?);
        }
        for g in &self.config.correlated {
            let base = g
                .keys
                .iter()
                .map(|k| get(&mut t, k))
                .collect::<Result<Vec<_>, _>>()?;
            for (k, v) in g.keys.iter().zip(g.draw(&mut rng, &base)?) {
                set(&mut t, k, v)?;
                values.push(get(&mut t, k)?);
            }
        }
        for tie in &self.config.tie {
            let v = get(&mut t, &tie.from)?;
            for k in &tie.to {
                set(&mut t, k, v)?;
            }
        }
        let mut s: Scenario = t
            .try_into()
            .map_err(|source| CampaignError::RunTree { run: i, source })?;
        s.noise.seed = seed;
        s.name = format!("{} run {i}", self.config.name);
        s.validate()
            .map_err(|source| CampaignError::RunScenario { run: i, source })?;
        Ok((seed, values, s))
    }
}

/// Reads an input file whole, refusing one larger than [`MAX_FILE_BYTES`] (`/dev/zero`).
pub fn read_bounded(path: &Path) -> Result<String, CampaignError> {
    sim_core::scenario::read_bounded(path).map_err(|e| match e {
        sim_core::scenario::ReadError::TooLarge { limit } => CampaignError::TooLarge {
            path: path.to_path_buf(),
            limit,
        },
        sim_core::scenario::ReadError::Io(source) => CampaignError::Read {
            path: path.to_path_buf(),
            source,
        },
    })
}
