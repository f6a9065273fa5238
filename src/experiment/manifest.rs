//! Manifests: a TOML file declaring what to compare, parsed strictly and validated.
//!
//! Every field is documented in `experiments/README.md`. Parsing is in two layers: the
//! top level with serde (`deny_unknown_fields`, line and column from toml's spans), then each
//! `[[envs]]` / `[[planners]]` table into the typed settings its `name` / `kind` selects.
//! Any error names the file, the line, the entry and the key.

use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::Spanned;

use super::claim_spec::ClaimSpec;
use super::manifest_kind::{ManifestKind, KIND_NAMES};
use crate::env::EnvConfig;
use crate::error::InputError;
use crate::model::ModelConfig;
use crate::plan::PlannerConfig;
use crate::settings::{key_path, quoted_list, SettingError};

/// A manifest, validated: every entry typed, every name unique.
#[derive(Debug, Clone)]
pub struct Manifest {
    pub path: PathBuf,
    /// Names the results directory `results/<name>/`.
    pub name: String,
    /// What the manifest is for: its `kind` key, or else its folder's (`ManifestKind::of_folder`).
    pub kind: ManifestKind,
    pub seeds: Vec<u64>,
    /// Planned episodes per trial, after the seed episodes (the paper's "episodes", §5).
    pub planned_episodes: usize,
    /// Leading episodes whose actions are uniform random (the model's first data), before the
    /// planned ones (Tschantz's `n_seed_episodes`).
    pub seed_episodes: usize,
    pub envs: Vec<EnvEntry>,
    pub planners: Vec<PlannerEntry>,
    /// The `[model]` table: trained before every planned episode when present.
    pub model: Option<ModelEntry>,
    pub sweeps: Vec<Sweep>,
    /// A reading's base (`base = "..."`), resolved: the manifest whose values this one inherits
    /// where it gives none, and whose committed trials of the planners this one does not list
    /// its own are paired with, per seed (the common random numbers of ARCHITECTURE.md,
    /// "Determinism", make that valid).
    pub base: Option<Box<Manifest>>,
    /// The `[[claims]]`: the tests its results are judged by, stated in data.
    pub claims: Vec<ClaimSpec>,
    /// The `compare` pairs (A, B) its report sets side by side, A − B paired per seed: its own,
    /// or its base's; empty when neither names any ([`Manifest::comparisons`] gives the default).
    pub compare: Vec<(String, String)>,
}

/// The `[model]` table: its typed settings and the raw table sweeps are applied to.
#[derive(Debug, Clone)]
pub struct ModelEntry {
    pub config: ModelConfig,
    pub table: toml::Table,
    pub line: usize,
}

/// One `[[envs]]` entry: its typed settings and the raw table sweeps are applied to.
#[derive(Debug, Clone)]
pub struct EnvEntry {
    pub config: EnvConfig,
    pub table: toml::Table,
    pub line: usize,
}

/// One `[[planners]]` entry.
#[derive(Debug, Clone)]
pub struct PlannerEntry {
    pub label: String,
    pub config: PlannerConfig,
    pub table: toml::Table,
    pub line: usize,
}

/// One `[[sweeps]]` entry: a key set to each of several values, one trial per value.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// `planner.<key>`, `env.<key>` or `model.<key>` (dotted paths reach nested tables).
    pub key: String,
    pub values: Vec<toml::Value>,
    /// Labels of the planners it applies to (all of them when the manifest gives none).
    pub planners: Vec<String>,
    pub line: usize,
}

impl Sweep {
    /// Which table the key addresses, and the path inside it.
    pub fn target(&self) -> (SweepTarget, Vec<&str>) {
        let mut parts = self.key.split('.');
        let target = match parts.next() {
            Some("env") => SweepTarget::Env,
            Some("model") => SweepTarget::Model,
            _ => SweepTarget::Planner,
        };
        (target, parts.collect())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepTarget {
    Env,
    Planner,
    Model,
}

/// The one level of every confirmation's tests (one-sided; a family under Holm).
pub const CONFIRMATION_ALPHA: f64 = 0.025;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    name: Spanned<String>,
    /// What the manifest is for (`KIND_NAMES`); its folder decides when absent.
    #[serde(default)]
    kind: Option<Spanned<String>>,
    /// A reading's base manifest, a path from the repository root.
    #[serde(default)]
    base: Option<Spanned<String>>,
    #[serde(default)]
    seeds: Option<Spanned<toml::Value>>,
    /// Renamed to `planned_episodes`; read only to say so.
    #[serde(default)]
    episodes: Option<Spanned<toml::Value>>,
    #[serde(default)]
    planned_episodes: Option<Spanned<i64>>,
    #[serde(default)]
    seed_episodes: Option<Spanned<i64>>,
    #[serde(default)]
    envs: Option<Spanned<Vec<Spanned<toml::Table>>>>,
    planners: Spanned<Vec<Spanned<toml::Table>>>,
    #[serde(default)]
    model: Option<Spanned<toml::Table>>,
    #[serde(default)]
    sweeps: Vec<Spanned<RawSweep>>,
    #[serde(default)]
    claims: Vec<Spanned<toml::Table>>,
    /// The pairs the report compares, `[["a", "b"], …]` by planner label.
    #[serde(default)]
    compare: Option<Spanned<Vec<Vec<String>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    key: String,
    values: Vec<toml::Value>,
    #[serde(default)]
    planners: Option<Vec<String>>,
}

impl Manifest {
    /// Read and validate the manifest at `path`.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let bytes = std::fs::read(path).map_err(|err| {
            let why = if path.is_dir() { "is a directory, expected a manifest file".to_string() } else { err.to_string() };
            InputError::new(format!("{}: cannot read manifest: {why}", path.display()))
        })?;
        let source = String::from_utf8(bytes).map_err(|err| {
            let at = err.utf8_error().valid_up_to();
            InputError::new(format!(
                "{}: manifest is not valid UTF-8 (byte {at}, line {}); TOML files must be UTF-8",
                path.display(),
                line_of(&String::from_utf8_lossy(err.as_bytes()), at)
            ))
        })?;
        Self::parse(path, &source)
    }

    /// Validate a manifest given as text; `path` names it in messages and, for a reading,
    /// is where its `base` is looked up from.
    pub fn parse(path: &Path, source: &str) -> Result<Self, InputError> {
        Self::parse_with_chain(path, source, &mut Vec::new())
    }

    /// `chain`: the manifests that named this one as their base, to refuse a cycle.
    fn parse_with_chain(path: &Path, source: &str, chain: &mut Vec<PathBuf>) -> Result<Self, InputError> {
        let ctx = Ctx { path, source };
        let raw = ctx.parse_top_level()?;

        let name = raw.name.get_ref().clone();
        check_safe_name("name", &name).map_err(|e| ctx.error(raw.name.span().start, "", e))?;
        let kind = match &raw.kind {
            None => ManifestKind::of_folder(path),
            Some(kind) => ManifestKind::named(kind.get_ref()).ok_or_else(|| {
                let names: Vec<&str> = KIND_NAMES.iter().map(|(n, _)| *n).collect();
                ctx.error(kind.span().start, "", SettingError::unknown_variant("kind", kind.get_ref(), &names))
            })?,
        };

        if kind == ManifestKind::Confirmation && raw.base.is_none() {
            let at = raw.kind.as_ref().map_or(0, |k| k.span().start);
            let why = "is \"confirmation\" (its `kind` key, or its folder `confirm/`), which needs a `base`: the manifest whose \
                       configuration it runs on fresh seeds (its seeds are the pilot)";
            return Err(ctx.error(at, "", SettingError::new("kind", why)));
        }
        let base = match &raw.base {
            None => None,
            Some(base) => Some(Box::new(ctx.base(base, chain)?)),
        };
        let inherit = |key: &str, why: &str| -> Result<(), InputError> {
            match base {
                Some(_) => Ok(()),
                None => Err(ctx.error(0, "", SettingError::new(key, format!("is missing: {why} (or name a `base` manifest to take it from)")))),
            }
        };
        let seeds = match &raw.seeds {
            Some(seeds) => ctx.seeds(seeds)?,
            None => {
                inherit("seeds", "the seeds every planner runs, a list or a count")?;
                base.as_ref().expect("checked").seeds.clone()
            }
        };
        if let Some(old) = &raw.episodes {
            let why = "was renamed `planned_episodes`: the planned episodes after the `seed_episodes`, which come in \
                       addition (the old `episodes` counted both: planned_episodes = episodes − seed_episodes)";
            return Err(ctx.error(old.span().start, "", SettingError::new("episodes", why)));
        }
        let planned_episodes = match (&raw.planned_episodes, &base) {
            (Some(planned), _) => ctx.count(planned, "planned_episodes", 1)?,
            (None, Some(base)) => base.planned_episodes,
            (None, None) => {
                let why = "is missing: how many planned episodes a trial runs after its seed episodes (paper §5: 10)";
                return Err(ctx.error(0, "", SettingError::new("planned_episodes", why)));
            }
        };
        let seed_episodes = match (&raw.seed_episodes, &base) {
            (Some(value), _) => ctx.count(value, "seed_episodes", 0)?,
            (None, Some(base)) => base.seed_episodes,
            (None, None) => 0,
        };

        let envs = match &raw.envs {
            Some(envs) => ctx.envs(envs)?,
            None => {
                inherit("envs", "declare at least one [[envs]] entry")?;
                base.as_ref().expect("checked").envs.clone()
            }
        };
        let planners = ctx.planners(&raw.planners, base.as_deref())?;
        let model = match (&raw.model, &base) {
            (Some(table), _) => {
                let line = line_of(source, table.span().start);
                let config = ModelConfig::from_table(table.get_ref().clone()).map_err(|e| ctx.error_at_line(line, "[model]", e))?;
                Some(ModelEntry { config, table: table.get_ref().clone(), line })
            }
            (None, Some(base)) => base.model.clone(),
            (None, None) => None,
        };
        let sweeps = ctx.sweeps(&raw.sweeps, &planners, model.is_some())?;
        let mut manifest = Manifest {
            path: path.to_path_buf(),
            name,
            kind,
            seeds,
            planned_episodes,
            seed_episodes,
            envs,
            planners,
            model,
            sweeps,
            base,
            claims: Vec::new(),
            compare: Vec::new(),
        };
        // Expanding checks what only the whole can: sweep values, labels after suffixes.
        manifest.trials()?;
        manifest.check_pairing(&ctx, &raw)?;
        manifest.claims = ctx.claims(&raw.claims, &manifest)?;
        manifest.compare = match &raw.compare {
            Some(pairs) => ctx.compare(pairs, &manifest)?,
            None => manifest.base.as_ref().map_or_else(Vec::new, |b| b.compare.clone()),
        };
        if manifest.kind == ManifestKind::Confirmation {
            manifest.check_confirmation(&ctx, &raw)?;
        }
        Ok(manifest)
    }

    /// A confirmation runs its base's configuration, unchanged, on fresh seeds, judged by tests
    /// registered before its first trial: it names its base, lists its seeds (none of the base's,
    /// which are the pilot), every planner of the base by label alone, and its claims, each
    /// `registered = "before"`; it sets nothing else.
    fn check_confirmation(&self, ctx: &Ctx, raw: &RawManifest) -> Result<(), InputError> {
        let at = raw.kind.as_ref().map_or(0, |k| k.span().start);
        let base = self.base.as_ref().expect("a confirmation's base is checked first");
        match &raw.seeds {
            Some(seeds) if matches!(seeds.get_ref(), toml::Value::Array(_)) => {
                let pilot: BTreeSet<u64> = base.seeds.iter().copied().collect();
                let shared: Vec<String> = self.seeds.iter().filter(|s| pilot.contains(s)).map(u64::to_string).collect();
                if !shared.is_empty() {
                    let why = format!(
                        "{} also {} the base's (the pilot's): a confirmation is judged on fresh seeds alone",
                        shared.join(", "),
                        if shared.len() == 1 { "is" } else { "are" }
                    );
                    return Err(ctx.error(seeds.span().start, "", SettingError::new("seeds", why)));
                }
            }
            Some(seeds) => return Err(ctx.error(seeds.span().start, "", SettingError::new("seeds", "must list its fresh seeds explicitly, e.g. [5, 6, 7]"))),
            None => return Err(ctx.error(at, "", SettingError::new("seeds", "is missing: a confirmation lists its fresh seeds, none of its base's"))),
        }
        let set: [(&str, Option<usize>); 5] = [
            ("envs", raw.envs.as_ref().map(|v| v.span().start)),
            ("model", raw.model.as_ref().map(|v| v.span().start)),
            ("planned_episodes", raw.planned_episodes.as_ref().map(|v| v.span().start)),
            ("seed_episodes", raw.seed_episodes.as_ref().map(|v| v.span().start)),
            ("sweeps", raw.sweeps.first().map(|v| v.span().start)),
        ];
        if let Some((key, Some(at))) = set.into_iter().find(|(_, at)| at.is_some()) {
            let why = "is set, but a confirmation runs its base's configuration unchanged: take it out (to change it, write a reading)";
            return Err(ctx.error(at, "", SettingError::new(key, why)));
        }
        for entry in raw.planners.get_ref() {
            if entry.get_ref().keys().any(|k| k != "label") {
                let why = "a confirmation names each planner of its base by `label` alone (it runs the base's settings unchanged)";
                return Err(ctx.error(entry.span().start, "[[planners]]", SettingError::new("", why)));
            }
        }
        if self.claims.is_empty() {
            return Err(ctx.error(at, "", SettingError::new("claims", "is missing: a confirmation registers the tests it is judged by as [[claims]]")));
        }
        if self.seeds.len() < 2 {
            let why = "lists one seed: a paired t test needs two at least (the sizes the pilot planned, e.g. 15)";
            return Err(ctx.error(raw.seeds.as_ref().map_or(at, |s| s.span().start), "", SettingError::new("seeds", why)));
        }
        if let Some(claim) = self.claims.iter().find(|c| c.alpha != CONFIRMATION_ALPHA) {
            let why = format!(
                "= {} in a confirmation, whose tests are one family judged under Holm at one level: it must be {CONFIRMATION_ALPHA} \
                 (one-sided, the level of the report's 95% intervals)",
                claim.alpha
            );
            return Err(ctx.error_at_line(claim.line, &format!("claim \"{}\"", claim.id), SettingError::new("alpha", why)));
        }
        if let Some(claim) = self.claims.iter().find(|c| matches!(c.hypothesis, super::claim_spec::Hypothesis::NoBetter { .. })) {
            let why = "= \"no-better\" is a null claim, which fresh seeds cannot confirm: register its equivalence                        (`hypothesis = \"equivalent\"` with the same margin)";
            return Err(ctx.error_at_line(claim.line, &format!("claim \"{}\"", claim.id), SettingError::new("hypothesis", why)));
        }
        if let Some(claim) = self.claims.iter().find(|c| c.registered != super::claim_spec::Registered::Before) {
            let why = "must be \"before\": a confirmation's tests are fixed before its first trial";
            return Err(ctx.error_at_line(claim.line, &format!("claim \"{}\"", claim.id), SettingError::new("registered", why)));
        }
        Ok(())
    }

    /// The manifests this one is paired with, nearest first: its base, the base's base, ….
    pub fn bases(&self) -> impl Iterator<Item = &Manifest> {
        std::iter::successors(self.base.as_deref(), |m| m.base.as_deref())
    }

    /// A reading that changes what every planner shares (environment, model, seeds, episodes, or
    /// sweeps an environment or model key) cannot be paired with its base's trials: it must run
    /// every planner of the base itself.
    fn check_pairing(&self, ctx: &Ctx, raw: &RawManifest) -> Result<(), InputError> {
        let (Some(base), Some(key)) = (&self.base, &raw.base) else { return Ok(()) };
        let shared = |m: &Manifest| -> Vec<String> {
            let envs = m.envs.iter().map(|e| serde_json::to_string(&e.config).expect("env settings serialize"));
            let model = m.model.as_ref().map(|m| serde_json::to_string(&m.config).expect("model settings serialize"));
            envs.chain(model).chain([format!("{:?} {} {}", m.seeds, m.planned_episodes, m.seed_episodes)]).collect()
        };
        let listed: BTreeSet<&str> = self.planners.iter().map(|p| p.label.as_str()).collect();
        let missing: Vec<String> = base.paired_labels().into_iter().filter(|l| !listed.contains(l.as_str())).collect();
        if missing.is_empty() {
            return Ok(());
        }
        // A sweep of an environment or model key gives the reading's variants settings no base
        // trial ran: none of them can be paired with the base's planners.
        if let Some(sweep) = self.sweeps.iter().find(|s| s.target().0 != SweepTarget::Planner) {
            let names: Vec<&str> = missing.iter().map(String::as_str).collect();
            let why = format!(
                "sweeps `{}`, a setting every planner shares, so its variants cannot be paired with the base's trials \
                 (which ran one value): list every planner of the base (missing: {}), or sweep a `planner.` key",
                sweep.key,
                quoted_list(&names)
            );
            return Err(ctx.error_at_line(sweep.line, "[[sweeps]]", SettingError::new("key", why)));
        }
        if shared(self) == shared(base) {
            return Ok(());
        }
        let names: Vec<&str> = missing.iter().map(String::as_str).collect();
        let why = format!(
            "this reading changes what its base's planners share (environment, model, seeds or episodes), so its \
             trials cannot be paired with the base's: list every planner of the base (missing: {})",
            quoted_list(&names)
        );
        Err(ctx.error(key.span().start, "", SettingError::new("base", why)))
    }

    /// Every planner label of the paired analysis in the order its report lists them: the
    /// farthest base's planners first, each nearer manifest's new labels after them.
    pub fn planner_order(&self) -> Vec<String> {
        let chain: Vec<&Manifest> = std::iter::once(self).chain(self.bases()).collect();
        let mut labels: Vec<String> = Vec::new();
        for m in chain.into_iter().rev() {
            labels.extend(m.planners.iter().map(|p| p.label.clone()).filter(|l| !labels.contains(l)).collect::<Vec<_>>());
        }
        labels
    }

    /// The pairs (A, B) the report compares, A − B paired per seed: the manifest's `compare`
    /// (or its base's), or else the default — the last planner of [`Manifest::planner_order`]
    /// (the method under study, listed last in the paper's manifests) against each planner
    /// before it, in order. A sweep's variants are paired by the analysis, variant with variant.
    pub fn comparisons(&self) -> Vec<(String, String)> {
        if !self.compare.is_empty() {
            return self.compare.clone();
        }
        let order = self.planner_order();
        let Some((last, before)) = order.split_last() else { return Vec::new() };
        before.iter().map(|b| (last.clone(), b.clone())).collect()
    }

    /// Every planner label a paired analysis of this manifest holds: its own, then its bases'
    /// that no nearer manifest replaces.
    pub fn paired_labels(&self) -> Vec<String> {
        let mut labels: Vec<String> = Vec::new();
        for m in std::iter::once(self).chain(self.bases()) {
            for p in &m.planners {
                if !labels.contains(&p.label) {
                    labels.push(p.label.clone());
                }
            }
        }
        labels
    }
}

/// Where a manifest came from, for messages.
struct Ctx<'a> {
    path: &'a Path,
    source: &'a str,
}

impl Ctx<'_> {
    fn error(&self, offset: usize, entry: &str, err: SettingError) -> InputError {
        let line = line_of(self.source, offset);
        let entry = if entry.is_empty() { String::new() } else { format!("{entry}: ") };
        InputError::new(format!("{}:{line}: {entry}{err}", self.path.display()))
    }

    pub(crate) fn error_at_line(&self, line: usize, entry: &str, err: SettingError) -> InputError {
        let entry = if entry.is_empty() { String::new() } else { format!("{entry}: ") };
        InputError::new(format!("{}:{line}: {entry}{err}", self.path.display()))
    }

    fn parse_top_level(&self) -> Result<RawManifest, InputError> {
        let de = toml::Deserializer::parse(self.source).map_err(|err| self.syntax_error(&err))?;
        serde_path_to_error::deserialize(de).map_err(|err| {
            let path = key_path(&err.path().to_string());
            self.toml_error(&err.into_inner(), &path)
        })
    }

    /// Invalid TOML: `file:line:column: invalid TOML: message`, then the line itself.
    fn syntax_error(&self, err: &toml::de::Error) -> InputError {
        let offset = err.span().map_or(0, |s| s.start);
        let (line, column) = line_col(self.source, offset);
        let text = self.source.lines().nth(line - 1).unwrap_or("");
        InputError::new(format!("{}:{line}:{column}: invalid TOML: {}\n    {line} | {text}", self.path.display(), err.message().trim()))
    }

    /// A toml error as `file:line:column: key `k`: message`.
    fn toml_error(&self, err: &toml::de::Error, path: &str) -> InputError {
        let message = crate::settings::readable(err.message().trim());
        let (line, column) = match err.span() {
            Some(span) => line_col(self.source, span.start),
            None => (1, 1),
        };
        let key = match message.strip_prefix("missing field `") {
            Some(rest) => rest.split('`').next().unwrap_or("").to_string(),
            None => path.to_string(),
        };
        let key = if key.is_empty() { String::new() } else { format!("key `{key}`: ") };
        InputError::new(format!("{}:{line}:{column}: {key}{message}", self.path.display()))
    }

    /// The manifest `base = "..."` names: a path from the repository root, looked up from this
    /// manifest's directory upward (so `experiments/paper-2core/x.toml` is found from
    /// `experiments/readings/`), parsed with everything a manifest is checked for.
    fn base(&self, base: &Spanned<String>, chain: &mut Vec<PathBuf>) -> Result<Manifest, InputError> {
        let at = base.span().start;
        let written = Path::new(base.get_ref());
        let here = self.path.canonicalize().unwrap_or_else(|_| self.path.to_path_buf());
        let found = if written.is_absolute() {
            Some(written.to_path_buf()).filter(|p| p.is_file())
        } else {
            here.ancestors().skip(1).map(|dir| dir.join(written)).find(|p| p.is_file())
        };
        let Some(found) = found else {
            let why = format!(
                "= \"{}\" names no manifest file (looked up from {} and each directory above it)",
                written.display(),
                here.parent().unwrap_or(&here).display()
            );
            return Err(self.error(at, "", SettingError::new("base", why)));
        };
        let found = found.canonicalize().unwrap_or(found);
        chain.push(here);
        if chain.contains(&found) {
            let why = format!("= \"{}\" leads back to a manifest that names it as its base: bases cannot form a cycle", written.display());
            return Err(self.error(at, "", SettingError::new("base", why)));
        }
        // Messages about the base name it as it was written, from the repository root.
        let shown = if written.is_absolute() { found.clone() } else { written.to_path_buf() };
        let source =
            std::fs::read_to_string(&found).map_err(|e| self.error(at, "", SettingError::new("base", format!("cannot read {}: {e}", shown.display()))))?;
        let mut parsed = Manifest::parse_with_chain(&found, &source, chain)?;
        parsed.path = shown;
        chain.pop();
        Ok(parsed)
    }

    fn count(&self, value: &Spanned<i64>, key: &str, min: i64) -> Result<usize, InputError> {
        let v = *value.get_ref();
        if v < min {
            return Err(self.error(value.span().start, "", SettingError::new(key, format!("= {v} must be at least {min}"))));
        }
        Ok(v as usize)
    }

    /// `seeds = [0, 1, 2]` (explicit values) or `seeds = 3` (shorthand for 0, 1, 2).
    fn seeds(&self, value: &Spanned<toml::Value>) -> Result<Vec<u64>, InputError> {
        let at = value.span().start;
        let bad = |why: String| self.error(at, "", SettingError::new("seeds", why));
        let seeds: Vec<u64> = match value.get_ref() {
            toml::Value::Integer(n) if *n >= 1 => (0..*n as u64).collect(),
            toml::Value::Integer(n) => return Err(bad(format!("= {n}: a seed count must be at least 1"))),
            toml::Value::Array(items) => items
                .iter()
                .map(|item| match item {
                    toml::Value::Integer(n) if *n >= 0 => Ok(*n as u64),
                    other => Err(bad(format!("entry {other} must be a non-negative integer"))),
                })
                .collect::<Result<_, _>>()?,
            other => return Err(bad(format!("expected a list of seeds or a count, found {}", other.type_str()))),
        };
        if seeds.is_empty() {
            return Err(bad("is empty: give at least one seed".into()));
        }
        let mut seen = BTreeSet::new();
        if let Some(dup) = seeds.iter().find(|s| !seen.insert(**s)) {
            return Err(bad(format!("seed {dup} appears twice")));
        }
        Ok(seeds)
    }

    /// The tables of `[[key]]`, each with its line; at least one.
    fn tables(&self, entries: &Spanned<Vec<Spanned<toml::Table>>>, key: &str) -> Result<Vec<(usize, toml::Table)>, InputError> {
        if entries.get_ref().is_empty() {
            let err = SettingError::new(key, format!("is empty: declare at least one [[{key}]] entry"));
            return Err(self.error(entries.span().start, "", err));
        }
        Ok(entries.get_ref().iter().map(|e| (line_of(self.source, e.span().start), e.get_ref().clone())).collect())
    }

    fn envs(&self, entries: &Spanned<Vec<Spanned<toml::Table>>>) -> Result<Vec<EnvEntry>, InputError> {
        let mut names = BTreeSet::new();
        let mut out = Vec::new();
        for (line, mut table) in self.tables(entries, "envs")? {
            let name = take_string(&mut table, "name", &EnvConfig::names()).map_err(|e| self.error_at_line(line, "[[envs]]", e))?;
            let what = format!("env \"{name}\"");
            let config = EnvConfig::from_table(&name, table.clone()).map_err(|e| self.error_at_line(line, &what, e))?;
            if !names.insert(name.clone()) {
                return Err(self.error_at_line(line, &what, SettingError::new("name", "is declared twice")));
            }
            out.push(EnvEntry { config, table, line });
        }
        Ok(out)
    }

    /// A reading's entry that gives only a `label` takes the planner of that label from its base
    /// unchanged (a reading that changes the environment lists every planner this way).
    fn planners(&self, entries: &Spanned<Vec<Spanned<toml::Table>>>, base: Option<&Manifest>) -> Result<Vec<PlannerEntry>, InputError> {
        let mut labels = BTreeSet::new();
        let mut out = Vec::new();
        for (line, mut table) in self.tables(entries, "planners")? {
            if let (Some(base), true, Some(toml::Value::String(label))) = (base, table.len() == 1, table.get("label")) {
                let inherited = std::iter::once(base).chain(base.bases()).find_map(|m| m.planners.iter().find(|p| &p.label == label));
                let Some(inherited) = inherited else {
                    let known = base.paired_labels();
                    let known: Vec<&str> = known.iter().map(String::as_str).collect();
                    let why = format!("names no planner of the base (its planners: {}); give a `kind` to declare a new one", quoted_list(&known));
                    return Err(self.error_at_line(line, &format!("planner \"{label}\""), SettingError::new("label", why)));
                };
                if !labels.insert(label.clone()) {
                    let err = SettingError::new("label", "is used by two planners; labels name results directories and must be unique");
                    return Err(self.error_at_line(line, &format!("planner \"{label}\""), err));
                }
                out.push(PlannerEntry { line, ..inherited.clone() });
                continue;
            }
            let kind = take_string(&mut table, "kind", &PlannerConfig::kinds()).map_err(|e| self.error_at_line(line, "[[planners]]", e))?;
            let label = match table.remove("label") {
                None => kind.clone(),
                Some(toml::Value::String(s)) => s,
                Some(other) => {
                    let err = SettingError::new("label", format!("expected a string, found {}", other.type_str()));
                    return Err(self.error_at_line(line, &format!("planner of kind \"{kind}\""), err));
                }
            };
            let what = format!("planner \"{label}\"");
            check_safe_name("label", &label).map_err(|e| self.error_at_line(line, &what, e))?;
            let config = PlannerConfig::from_table(&kind, table.clone()).map_err(|e| self.error_at_line(line, &what, e))?;
            if !labels.insert(label.clone()) {
                let err = SettingError::new("label", "is used by two planners; labels name results directories and must be unique");
                return Err(self.error_at_line(line, &what, err));
            }
            out.push(PlannerEntry { label, config, table, line });
        }
        Ok(out)
    }

    /// The `[[claims]]` of `manifest` (its environments and planners known), ids unique.
    fn claims(&self, raw: &[Spanned<toml::Table>], manifest: &Manifest) -> Result<Vec<ClaimSpec>, InputError> {
        let envs: Vec<&str> = manifest.envs.iter().map(|e| e.config.name()).collect();
        let labels = manifest.paired_labels();
        let mut out: Vec<ClaimSpec> = Vec::new();
        for entry in raw {
            let line = line_of(self.source, entry.span().start);
            let id = entry.get_ref().get("id").and_then(|v| v.as_str()).map_or("[[claims]]".to_string(), |id| format!("claim \"{id}\""));
            let claim = ClaimSpec::from_table(entry.get_ref().clone(), line, &envs, &labels).map_err(|e| self.error_at_line(line, &id, e))?;
            if out.iter().any(|c| c.id == claim.id) {
                return Err(self.error_at_line(line, &id, SettingError::new("id", "is used by two claims; ids name the report's rows and must be unique")));
            }
            out.push(claim);
        }
        Ok(out)
    }

    /// `compare = [["a", "b"], …]`: each a pair of two different planner labels of the paired
    /// analysis, none twice.
    fn compare(&self, raw: &Spanned<Vec<Vec<String>>>, manifest: &Manifest) -> Result<Vec<(String, String)>, InputError> {
        let err = |why: String| self.error(raw.span().start, "", SettingError::new("compare", why));
        let labels = manifest.paired_labels();
        let names: Vec<&str> = labels.iter().map(String::as_str).collect();
        if raw.get_ref().is_empty() {
            return Err(err(
                "is empty: name at least one pair [\"a\", \"b\"], or leave it out for the default (the last planner against each before it)".into()
            ));
        }
        let mut out: Vec<(String, String)> = Vec::new();
        for pair in raw.get_ref() {
            let [a, b] = pair.as_slice() else {
                return Err(err(format!("{pair:?} is not a pair: each entry is [\"a\", \"b\"], two planner labels (A − B is compared)")));
            };
            if let Some(unknown) = [a, b].into_iter().find(|l| !labels.contains(l)) {
                return Err(err(format!("names \"{unknown}\", which is no planner here; the planners are {}", quoted_list(&names))));
            }
            if a == b {
                return Err(err(format!("pairs \"{a}\" with itself: name two different planners")));
            }
            if out.iter().any(|(x, y)| (x == a && y == b) || (x == b && y == a)) {
                return Err(err(format!("names the pair \"{a}\", \"{b}\" twice (a pair read either way is one comparison)")));
            }
            out.push((a.clone(), b.clone()));
        }
        Ok(out)
    }

    fn sweeps(&self, raw: &[Spanned<RawSweep>], planners: &[PlannerEntry], has_model: bool) -> Result<Vec<Sweep>, InputError> {
        let mut out = Vec::new();
        for entry in raw {
            let line = line_of(self.source, entry.span().start);
            let sweep = entry.get_ref();
            let what = format!("sweep over \"{}\"", sweep.key);
            let err = |e: SettingError| self.error_at_line(line, &what, e);
            let parts: Vec<&str> = sweep.key.split('.').collect();
            if parts.len() < 2 || !matches!(parts[0], "planner" | "env" | "model") || parts.iter().any(|p| p.is_empty()) {
                // `tree.simulations` is almost always `planner.tree.simulations` misspelt.
                let hint = if parts.iter().all(|p| !p.is_empty()) && !matches!(parts[0], "planner" | "env" | "model") {
                    format!(" (a planner's setting is `planner.{}`)", sweep.key)
                } else {
                    String::new()
                };
                return Err(err(SettingError::new("key", format!("must be `planner.<key>`, `env.<key>` or `model.<key>`{hint}"))));
            }
            if parts[0] == "model" && !has_model {
                return Err(err(SettingError::new("key", "sweeps a `model.` key, but the manifest has no [model] table")));
            }
            if sweep.values.is_empty() {
                return Err(err(SettingError::new("values", "is empty: give at least one value")));
            }
            let labels = match &sweep.planners {
                Some(labels) if labels.is_empty() => return Err(err(SettingError::new("planners", "is empty: omit it to sweep every planner"))),
                Some(labels) => labels.clone(),
                None => planners.iter().map(|p| p.label.clone()).collect(),
            };
            for label in &labels {
                if !planners.iter().any(|p| &p.label == label) {
                    let known: Vec<&str> = planners.iter().map(|p| p.label.as_str()).collect();
                    let why = format!("names planner \"{label}\", which is not declared (declared: {})", quoted_list(&known));
                    return Err(err(SettingError::new("planners", why)));
                }
            }
            if sweep.planners.is_none() && parts[0] == "planner" {
                // Swept on every planner: say which planners lack the key, and which to name.
                let has_key = |p: &PlannerEntry| {
                    let mut table = p.table.clone();
                    super::trial::set_path(&mut table, &parts[1..], sweep.values[0].clone()).is_ok()
                        && PlannerConfig::from_table(p.config.kind(), table).is_ok()
                };
                let (with, without): (Vec<&PlannerEntry>, Vec<&PlannerEntry>) = planners.iter().partition(|p| has_key(p));
                if !with.is_empty() && !without.is_empty() {
                    let names = |ps: &[&PlannerEntry]| quoted_list(&ps.iter().map(|p| p.label.as_str()).collect::<Vec<_>>());
                    let why = format!(
                        "sweeps every planner, but {} {} no `{}`: name the planners that have it, `planners = [{}]`",
                        names(&without),
                        if without.len() == 1 { "has" } else { "have" },
                        parts[1..].join("."),
                        names(&with)
                    );
                    return Err(err(SettingError::new("planners", why)));
                }
            }
            out.push(Sweep { key: sweep.key.clone(), values: sweep.values.clone(), planners: labels, line });
        }
        Ok(out)
    }
}

impl Manifest {
    pub(crate) fn error_at_line(&self, line: usize, entry: &str, err: SettingError) -> InputError {
        Ctx { path: &self.path, source: "" }.error_at_line(line, entry, err)
    }
}

/// Remove `key` from `table`, requiring a string (one of `expected`, checked by the caller).
fn take_string(table: &mut toml::Table, key: &str, expected: &[&str]) -> Result<String, SettingError> {
    match table.remove(key) {
        Some(toml::Value::String(s)) => Ok(s),
        Some(other) => Err(SettingError::new(key, format!("expected a string, found {}", other.type_str()))),
        None => Err(SettingError::new(key, format!("is missing, expected one of {}", quoted_list(expected)))),
    }
}

/// Names that become directory names: ASCII letters, digits, `-`, `_`, `.`; not `.`/`..`.
/// The error names `key`, the setting that holds the name.
pub fn check_safe_name(key: &str, name: &str) -> Result<(), SettingError> {
    let ok = !name.is_empty() && name != "." && name != ".." && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(SettingError::new(key, format!("= \"{name}\" must be a non-empty name of ASCII letters, digits, '-', '_' or '.' (it names a directory)")))
    }
}

/// 1-based line of byte `offset` in `source`.
fn line_of(source: &str, offset: usize) -> usize {
    line_col(source, offset).0
}

/// 1-based (line, column) of byte `offset`.
fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let before = &source[..offset.min(source.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |nl| before.len() - nl - 1) + 1;
    (line, column)
}
