//! Registries of named kinds — the planners (`plan::registry`) and the environments
//! (`env::registry`): each kind is one file that owns its name and its settings, plus one line in
//! its family's list. A manifest entry resolves through the list to a [`Tagged`] value, which
//! serialises as `{"<tag>": name, ...settings}` — the same JSON (and so the same configuration
//! hash) as a serde internally tagged enum — and deserialises back through the same list.
//! An unknown name is a clear error listing the known ones, never a default.

use std::any::Any;
use std::fmt;
use std::marker::PhantomData;
use std::sync::RwLock;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::settings::{deserialize_table, SettingError};

/// A family of kinds: the trait object its settings are, and where its kinds are listed.
pub trait Family: 'static {
    /// The settings trait object (`dyn PlannerSettings`, `dyn EnvSettings`).
    type Settings: ?Sized + Settings;
    /// The key that names the kind in a manifest entry and in the JSON (`kind`, `name`).
    const TAG: &'static str;
    /// The kinds this crate ships, in the order messages list them.
    fn built_in() -> &'static [&'static dyn Kind<Self>];
    /// Kinds registered at run time ([`register`]).
    fn extra() -> &'static RwLock<Vec<&'static dyn Kind<Self>>>;
    /// Why a name is unknown, when there is more to say than the list of known ones (a kind left
    /// out of this build).
    fn unknown_hint(_name: &str) -> Option<&'static str> {
        None
    }
}

/// What every kind's settings can do, whatever the family.
pub trait Settings: AsAny + erased_serde::Serialize + fmt::Debug + Send + Sync + 'static {
    /// Checks serde cannot express (sizes, orderings between keys).
    fn validate(&self) -> Result<(), SettingError>;
}

/// The settings as `Any`, to get their concrete type back (every `'static` type has it).
pub trait AsAny {
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// One named kind of a family: how to read its settings.
pub trait Kind<F: Family + ?Sized>: Sync {
    fn name(&self) -> &'static str;
    /// The settings from a manifest table (the tag removed), not yet validated.
    fn read_table(&self, table: toml::Table) -> Result<Box<F::Settings>, SettingError>;
    /// The settings from their JSON (a `seed-<k>.json`'s configuration, the tag removed).
    fn read_json(&self, value: serde_json::Value) -> Result<Box<F::Settings>, serde_json::Error>;
    /// A copy of `settings` (which this kind made).
    fn clone_settings(&self, settings: &F::Settings) -> Box<F::Settings>;
}

/// How a family boxes settings of type `C` as its trait object (`Box::new(c)`, unsized).
pub trait Boxes<C>: Family {
    fn boxed(settings: C) -> Box<Self::Settings>;
}

/// The usual kind: settings of type `C`, deserialised with serde.
pub struct Typed<F: Family, C> {
    name: &'static str,
    _family: PhantomData<fn() -> (F, C)>,
}

impl<F: Family, C> Typed<F, C> {
    pub const fn new(name: &'static str) -> Self {
        Self { name, _family: PhantomData }
    }
}

impl<F: Boxes<C>, C: DeserializeOwned + Clone + 'static> Kind<F> for Typed<F, C> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn read_table(&self, table: toml::Table) -> Result<Box<F::Settings>, SettingError> {
        deserialize_table::<C>(table).map(F::boxed)
    }

    fn read_json(&self, value: serde_json::Value) -> Result<Box<F::Settings>, serde_json::Error> {
        serde_json::from_value::<C>(value).map(F::boxed)
    }

    fn clone_settings(&self, settings: &F::Settings) -> Box<F::Settings> {
        let typed = AsAny::as_any(settings).downcast_ref::<C>().expect("settings made by this kind");
        F::boxed(typed.clone())
    }
}

/// Every kind of family `F`: the built-in ones, then those registered at run time.
pub fn kinds<F: Family>() -> Vec<&'static dyn Kind<F>> {
    let mut all = F::built_in().to_vec();
    all.extend(F::extra().read().expect("registry lock").iter().copied());
    all
}

/// The names of every kind of `F`, for messages and listings.
pub fn names<F: Family>() -> Vec<&'static str> {
    kinds::<F>().iter().map(|k| k.name()).collect()
}

fn lookup<F: Family>(name: &str) -> Option<&'static dyn Kind<F>> {
    kinds::<F>().into_iter().find(|k| k.name() == name)
}

/// A second kind under a name already taken.
#[derive(Debug, thiserror::Error)]
#[error("{tag} \"{name}\" is already registered")]
pub struct AlreadyRegistered {
    pub tag: &'static str,
    pub name: &'static str,
}

/// Add a kind to family `F` at run time (a planner or environment defined outside this crate,
/// as the registry test does). A name already taken is refused.
pub fn register<F: Family>(kind: &'static dyn Kind<F>) -> Result<(), AlreadyRegistered> {
    if lookup::<F>(kind.name()).is_some() {
        return Err(AlreadyRegistered { tag: F::TAG, name: kind.name() });
    }
    F::extra().write().expect("registry lock").push(kind);
    Ok(())
}

/// A kind's name and its settings: a planner's or an environment's resolved configuration.
pub struct Tagged<F: Family> {
    kind: &'static dyn Kind<F>,
    settings: Box<F::Settings>,
}

impl<F: Family> Tagged<F> {
    /// The settings of kind `name` from its manifest table (the tag removed), validated.
    pub fn from_table(name: &str, table: toml::Table) -> Result<Self, SettingError> {
        let kind = lookup::<F>(name).ok_or_else(|| {
            let err = SettingError::unknown_variant(F::TAG, name, &names::<F>());
            match F::unknown_hint(name) {
                Some(hint) => SettingError::new(err.key, format!("{}; {hint}", err.message)),
                None => err,
            }
        })?;
        let settings = kind.read_table(table)?;
        settings.validate()?;
        Ok(Self { kind, settings })
    }

    pub fn name(&self) -> &'static str {
        self.kind.name()
    }

    pub fn settings(&self) -> &F::Settings {
        &self.settings
    }

    /// The settings as their concrete type, when they are a `T`.
    pub fn get<T: 'static>(&self) -> Option<&T> {
        AsAny::as_any(&*self.settings).downcast_ref::<T>()
    }

    fn json(&self) -> String {
        serde_json::to_string(self).expect("settings serialise")
    }
}

impl<F: Family> Clone for Tagged<F> {
    fn clone(&self) -> Self {
        Self { kind: self.kind, settings: self.kind.clone_settings(&self.settings) }
    }
}

impl<F: Family> fmt::Debug for Tagged<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({:?})", self.name(), self.settings)
    }
}

impl<F: Family> PartialEq for Tagged<F> {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name() && self.json() == other.json()
    }
}

/// The settings' own fields, through erased-serde (they are a trait object).
struct Fields<'a, T: ?Sized>(&'a T);

impl<T: ?Sized + erased_serde::Serialize> Serialize for Fields<'_, T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        erased_serde::serialize(self.0, serializer)
    }
}

/// The one-entry map `{tag: name}`.
struct TagEntry(&'static str, &'static str);

impl Serialize for TagEntry {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(1))?;
        map.serialize_entry(self.0, self.1)?;
        map.end()
    }
}

/// The tag first, then the settings' fields in their order: what serde writes for an
/// internally tagged enum, so the hashes of resolved configurations are unchanged.
#[derive(Serialize)]
#[serde(bound = "")]
struct Wire<'a, T: ?Sized + erased_serde::Serialize> {
    #[serde(flatten)]
    tag: TagEntry,
    #[serde(flatten)]
    settings: Fields<'a, T>,
}

impl<F: Family> Serialize for Tagged<F> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        Wire { tag: TagEntry(F::TAG, self.name()), settings: Fields(&*self.settings) }.serialize(serializer)
    }
}

impl<'de, F: Family> Deserialize<'de> for Tagged<F> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut value = serde_json::Map::deserialize(deserializer)?;
        let name = match value.remove(F::TAG) {
            Some(serde_json::Value::String(name)) => name,
            _ => return Err(D::Error::missing_field(F::TAG)),
        };
        let kind = lookup::<F>(&name).ok_or_else(|| D::Error::unknown_variant(&name, &[]))?;
        let settings = kind.read_json(serde_json::Value::Object(value)).map_err(D::Error::custom)?;
        Ok(Self { kind, settings })
    }
}
