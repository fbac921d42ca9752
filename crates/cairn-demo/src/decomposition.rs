//! The decomposition as data: the typed form of a decomposition file, its parser and its writer.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use cairn_env::Layout;
use serde::de::{self, MapAccess, Visitor};
use serde::ser::{SerializeMap, SerializeStruct};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::subgoal_label;
use crate::{BoundDecomposition, DemoError};

/// A task decomposition: the subgoals to hand the agent, in order, the last being the final task.
///
/// Read it from TOML with [`Decomposition::from_toml_str`] or [`Decomposition::from_file`], check it against an
/// env's layouts with [`Decomposition::bind`], then compute subgoals with the [`BoundDecomposition`]. The schema is
/// described in the [crate documentation](crate#the-decomposition-format).
///
/// ```
/// use cairn_demo::{Decomposition, Source};
/// let d = Decomposition::from_toml_str(r#"
///     [[subgoal]]
///     name = "reach"
///     goal = { gripper = { now = "block" }, block = "now" }
///
///     [[subgoal]]
///     goal = { gripper = "final", block = "final" }
/// "#).unwrap();
/// assert_eq!(d.subgoals.len(), 2);
/// assert_eq!(d.subgoals[0].goal["block"], Source::now());
/// ```
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decomposition {
    /// The task this decomposition was written for (informative only; binding checks the layouts, not the name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<String>,
    /// The subgoals in the order they are handed over (`[[subgoal]]` tables in TOML). The last one must be the final
    /// task: every component comes from `final`.
    #[serde(rename = "subgoal", default)]
    pub subgoals: Vec<Subgoal>,
    /// The file it was read from ([`Decomposition::from_file`]), named in the errors of validation and binding.
    #[serde(skip)]
    file: Option<String>,
}

/// Two decompositions are equal when they give the same subgoals for the same task, wherever they were read from.
impl PartialEq for Decomposition {
    fn eq(&self, other: &Self) -> bool {
        self.task == other.task && self.subgoals == other.subgoals
    }
}

/// One subgoal: where each component of the goal vector comes from.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Subgoal {
    /// A short name for reports and error messages (`open-door`, `grasp`, ...).
    #[serde(default)]
    pub name: Option<String>,
    /// Per goal component (by its name in the env's goal layout), the source of its value. Every component of the
    /// goal layout needs exactly one entry.
    pub goal: BTreeMap<String, Source>,
}

/// Where the value of one goal component comes from, recomputed in every state: an origin plus an optional
/// offset.
///
/// In TOML (for a component `c` of width `w`):
///
/// | TOML | value |
/// |---|---|
/// | `c = "final"` | `c` of the final goal |
/// | `c = "now"` | `c` of the current achieved goal |
/// | `c = { final = "x" }` | component `x` of the final goal (`x` must have width `w`) |
/// | `c = { now = "x" }` | component `x` of the current achieved goal |
/// | `c = { observation = "x" }` | component `x` of the current observation |
/// | `c = { constant = [..] }` | the `w` numbers given |
///
/// Every table form takes an optional `offset = [..]` of `w` numbers, added entrywise.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// Where the value is read.
    pub origin: Origin,
    /// Added entrywise to the value, one number per entry of the component.
    pub offset: Option<Vec<f32>>,
}

/// Where a [`Source`] reads its value.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// A component of the final goal; `None` reads the component being filled.
    Final(Option<String>),
    /// A component of the current achieved goal ("now"); `None` reads the component being filled.
    Now(Option<String>),
    /// A component of the current observation (DoorKey's key and door positions are in the observation, not in
    /// the goal).
    Observation(String),
    /// Fixed numbers, one per entry of the component.
    Constant(Vec<f32>),
}

impl Source {
    fn of(origin: Origin) -> Self {
        Self { origin, offset: None }
    }

    /// `"final"`: the component being filled, from the final goal.
    #[must_use]
    pub fn final_goal() -> Self {
        Self::of(Origin::Final(None))
    }

    /// `"now"`: the component being filled, from the current achieved goal.
    #[must_use]
    pub fn now() -> Self {
        Self::of(Origin::Now(None))
    }

    /// `{ final = "component" }`.
    #[must_use]
    pub fn final_of(component: impl Into<String>) -> Self {
        Self::of(Origin::Final(Some(component.into())))
    }

    /// `{ now = "component" }`.
    #[must_use]
    pub fn now_of(component: impl Into<String>) -> Self {
        Self::of(Origin::Now(Some(component.into())))
    }

    /// `{ observation = "component" }`.
    #[must_use]
    pub fn observation(component: impl Into<String>) -> Self {
        Self::of(Origin::Observation(component.into()))
    }

    /// `{ constant = value }`.
    #[must_use]
    pub fn constant(value: impl Into<Vec<f32>>) -> Self {
        Self::of(Origin::Constant(value.into()))
    }

    /// The same origin with `offset` (replacing any offset it had).
    #[must_use]
    pub fn with_offset(self, offset: impl Into<Vec<f32>>) -> Self {
        Self { origin: self.origin, offset: Some(offset.into()) }
    }

    /// Whether this source is the final goal's own value of `component` (no other component, no non-zero offset).
    #[must_use]
    pub fn is_final_of_itself(&self, component: &str) -> bool {
        matches!(&self.origin, Origin::Final(c) if c.as_deref().is_none_or(|c| c == component))
            && self.offset.as_ref().is_none_or(|o| o.iter().all(|v| *v == 0.0))
    }

    /// The keyword, the component name it reads (`None`: the one it fills, or a constant) and the constant.
    fn parts(&self) -> (&'static str, Option<&str>, Option<&[f32]>) {
        match &self.origin {
            Origin::Final(c) => ("final", c.as_deref(), None),
            Origin::Now(c) => ("now", c.as_deref(), None),
            Origin::Observation(c) => ("observation", Some(c.as_str()), None),
            Origin::Constant(v) => ("constant", None, Some(v.as_slice())),
        }
    }

    /// Whether it is written as a bare keyword (`"final"`, `"now"`).
    fn is_keyword(&self) -> bool {
        self.offset.is_none() && matches!(self.origin, Origin::Final(None) | Origin::Now(None))
    }
}

fn write_numbers(f: &mut fmt::Formatter<'_>, values: &[f32]) -> fmt::Result {
    write!(f, "[")?;
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            write!(f, ", ")?;
        }
        write!(f, "{v:?}")?;
    }
    write!(f, "]")
}

/// The source in TOML (inline) syntax, e.g. `{ now = "block", offset = [0.03, 0.0, 0.0] }`.
impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (key, component, constant) = self.parts();
        if self.is_keyword() {
            return write!(f, "\"{key}\"");
        }
        match (component, constant) {
            (_, Some(values)) => {
                write!(f, "{{ constant = ")?;
                write_numbers(f, values)?;
            }
            (Some(c), None) => write!(f, "{{ {key} = \"{c}\"")?,
            (None, None) => write!(f, "{{ {key} = <this component>")?,
        }
        if let Some(offset) = &self.offset {
            write!(f, ", offset = ")?;
            write_numbers(f, offset)?;
        }
        write!(f, " }}")
    }
}

const SOURCE_KEYS: &[&str] = &["final", "now", "observation", "constant", "offset"];

struct SourceVisitor;

impl<'de> Visitor<'de> for SourceVisitor {
    type Value = Source;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "a source: \"final\", \"now\", or a table with one of the keys `final`, `now`, `observation`, `constant` (and optionally `offset`)"
        )
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Source, E> {
        match v {
            "final" => Ok(Source::final_goal()),
            "now" => Ok(Source::now()),
            other => Err(E::custom(format!(
                "unknown source `{other}`: expected \"final\", \"now\", or a table such as {{ now = \"block\" }}, {{ final = \"block\" }}, {{ observation = \"key\" }}, {{ constant = [0.03] }}"
            ))),
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Source, A::Error> {
        let mut origin: Option<(&'static str, Origin)> = None;
        let mut offset: Option<Vec<f32>> = None;
        while let Some(key) = map.next_key::<String>()? {
            let key: &'static str = match key.as_str() {
                "final" => "final",
                "now" => "now",
                "observation" => "observation",
                "constant" => "constant",
                "offset" => {
                    if offset.is_some() {
                        return Err(de::Error::duplicate_field("offset"));
                    }
                    offset = Some(map.next_value()?);
                    continue;
                }
                other => return Err(de::Error::unknown_field(other, SOURCE_KEYS)),
            };
            if let Some((first, _)) = &origin {
                return Err(de::Error::custom(format!(
                    "a source takes exactly one of `final`, `now`, `observation`, `constant`, but both `{first}` and `{key}` are given"
                )));
            }
            let value = match key {
                "final" => Origin::Final(Some(map.next_value()?)),
                "now" => Origin::Now(Some(map.next_value()?)),
                "observation" => Origin::Observation(map.next_value()?),
                _ => Origin::Constant(map.next_value()?),
            };
            origin = Some((key, value));
        }
        match origin {
            None => {
                Err(de::Error::custom("a source table needs one of the keys `final`, `now`, `observation`, `constant`"))
            }
            Some((_, origin)) => Ok(Source { origin, offset }),
        }
    }
}

impl<'de> Deserialize<'de> for Source {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(SourceVisitor)
    }
}

/// A source as written for component `own`: the keyword forms stay keywords; a table form that reads the
/// component it fills names `own` explicitly.
struct SourceSer<'a> {
    own: &'a str,
    source: &'a Source,
}

impl Serialize for SourceSer<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let (key, component, constant) = self.source.parts();
        if self.source.is_keyword() {
            return serializer.serialize_str(key);
        }
        let offset = &self.source.offset;
        let mut map = serializer.serialize_map(Some(1 + usize::from(offset.is_some())))?;
        match constant {
            Some(values) => map.serialize_entry(key, &Numbers(values))?,
            None => map.serialize_entry(key, component.unwrap_or(self.own))?,
        }
        if let Some(offset) = offset {
            map.serialize_entry("offset", &Numbers(offset))?;
        }
        map.end()
    }
}

impl Serialize for Source {
    /// Serialises the keyword forms as strings and the others as tables. A `final` or `now` source without a
    /// component name but with an offset needs the name of the component it fills: serialise the whole
    /// [`Decomposition`] (which supplies it) instead; on its own it is an error.
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        if !self.is_keyword() && matches!(self.origin, Origin::Final(None) | Origin::Now(None)) {
            return Err(serde::ser::Error::custom(
                "a source with an offset but no component name can only be written as part of a subgoal",
            ));
        }
        SourceSer { own: "", source: self }.serialize(serializer)
    }
}

struct GoalSer<'a>(&'a BTreeMap<String, Source>);

impl Serialize for GoalSer<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (own, source) in self.0 {
            map.serialize_entry(own, &SourceSer { own, source })?;
        }
        map.end()
    }
}

impl Serialize for Subgoal {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("Subgoal", 1 + usize::from(self.name.is_some()))?;
        if let Some(name) = &self.name {
            s.serialize_field("name", name)?;
        } else {
            s.skip_field("name")?;
        }
        s.serialize_field("goal", &GoalSer(&self.goal))?;
        s.end()
    }
}

impl Subgoal {
    /// A subgoal with the given name and component sources.
    #[must_use]
    pub fn new<S: Into<String>>(name: Option<&str>, goal: impl IntoIterator<Item = (S, Source)>) -> Self {
        Self { name: name.map(str::to_string), goal: goal.into_iter().map(|(k, v)| (k.into(), v)).collect() }
    }
}

/// Numbers written as the shortest decimals that read back to the same `f32` (`0.03`, not `0.029999999329447746`).
struct Numbers<'a>(&'a [f32]);

impl Serialize for Numbers<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.iter().map(|v| v.to_string().parse::<f64>().unwrap_or(f64::from(*v))))
    }
}

impl Decomposition {
    /// The most subgoals a decomposition may have: subtask indices are `u16`.
    pub const MAX_SUBGOALS: usize = u16::MAX as usize;

    /// Parses a decomposition from TOML text and checks what can be checked without layouts (see
    /// [`Decomposition::validate`]).
    ///
    /// # Errors
    /// [`DemoError::Parse`] naming the line, column and offending key or value, or an error of
    /// [`Decomposition::validate`].
    pub fn from_toml_str(text: &str) -> Result<Self, DemoError> {
        Self::parse_named(text, "<string>")
    }

    /// Reads and parses a decomposition file.
    ///
    /// # Errors
    /// [`DemoError::Io`] when the file cannot be read; otherwise as [`Decomposition::from_toml_str`], with the path
    /// in the message.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, DemoError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| DemoError::Io { path: path.display().to_string(), message: e.to_string() })?;
        let mut decomposition: Self =
            toml::from_str(&text).map_err(|e| DemoError::from_toml(&text, &path.display().to_string(), &e))?;
        decomposition.file = Some(path.display().to_string());
        decomposition.validate()?;
        Ok(decomposition)
    }

    /// Parses `text`, naming `origin` in errors.
    pub(crate) fn parse_named(text: &str, origin: &str) -> Result<Self, DemoError> {
        let decomposition: Self = toml::from_str(text).map_err(|e| DemoError::from_toml(text, origin, &e))?;
        decomposition.validate()?;
        Ok(decomposition)
    }

    /// A decomposition of `subgoals`, written for `task` (informative only), not read from a file.
    #[must_use]
    pub fn new(task: Option<&str>, subgoals: Vec<Subgoal>) -> Self {
        Self { task: task.map(str::to_string), subgoals, file: None }
    }

    /// The decomposition whose only subgoal, `goal`, is the final goal: every component of `goal_layout` from
    /// `final`. Abstract demonstrations with it change nothing.
    #[must_use]
    pub fn final_goal_only(goal_layout: &Layout) -> Self {
        Self::new(None, vec![Subgoal::new(Some("goal"), goal_layout.names().map(|n| (n, Source::final_goal())))])
    }

    /// The file this decomposition was read from, if it was read with [`Decomposition::from_file`].
    #[must_use]
    pub fn file(&self) -> Option<&str> {
        self.file.as_deref()
    }

    /// `error` placed in the file this decomposition came from, if any.
    fn in_file(&self, error: DemoError) -> DemoError {
        match &self.file {
            Some(path) => DemoError::InFile { path: path.clone(), source: Box::new(error) },
            None => error,
        }
    }

    /// Writes the decomposition as TOML that [`Decomposition::from_toml_str`] reads back to the same value.
    ///
    /// # Errors
    /// [`DemoError::Parse`] if the TOML writer refuses a value (it does not for decompositions that validate).
    pub fn to_toml_string(&self) -> Result<String, DemoError> {
        toml::to_string(self).map_err(|e| DemoError::Parse { origin: "<output>".into(), message: e.to_string() })
    }

    /// Checks what does not need the env's layouts: at least one subgoal, at most [`Decomposition::MAX_SUBGOALS`],
    /// and finite offsets and constants.
    ///
    /// # Errors
    /// [`DemoError::NoSubgoals`], [`DemoError::TooManySubgoals`] or [`DemoError::NonFinite`] naming the subgoal and
    /// the component.
    pub fn validate(&self) -> Result<(), DemoError> {
        self.validate_subgoals().map_err(|e| self.in_file(e))
    }

    fn validate_subgoals(&self) -> Result<(), DemoError> {
        if self.subgoals.is_empty() {
            return Err(DemoError::NoSubgoals);
        }
        if self.subgoals.len() > Self::MAX_SUBGOALS {
            return Err(DemoError::TooManySubgoals { count: self.subgoals.len(), max: Self::MAX_SUBGOALS });
        }
        for (i, subgoal) in self.subgoals.iter().enumerate() {
            for (component, source) in &subgoal.goal {
                let constant = match &source.origin {
                    Origin::Constant(value) => Some(("constant", value.as_slice())),
                    _ => None,
                };
                let offset = source.offset.as_deref().map(|o| ("offset", o));
                for (what, values) in constant.into_iter().chain(offset) {
                    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                        return Err(DemoError::NonFinite {
                            subgoal: subgoal_label(i, subgoal.name.as_deref()),
                            component: component.clone(),
                            what,
                            index,
                            value,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Checks the decomposition against an env's goal and observation layouts and compiles it for fast evaluation.
    ///
    /// Checked, in this order for each subgoal: every component named exists in the goal layout; every component
    /// of the goal layout has a source; every referenced component exists (in the goal layout for `final` / `now`,
    /// in the observation layout for `observation`) and has the width of the component it fills; every offset and
    /// constant has that width too. Then: the last subgoal is the final task (every component is `"final"`).
    ///
    /// # Errors
    /// [`DemoError::UnknownComponent`], [`DemoError::MissingComponent`], [`DemoError::UnknownSource`],
    /// [`DemoError::WidthMismatch`], [`DemoError::LastNotFinal`], or an error of [`Decomposition::validate`]; each
    /// names the subgoal (index and name) and the component.
    pub fn bind(&self, goal_layout: &Layout, observation_layout: &Layout) -> Result<BoundDecomposition, DemoError> {
        self.validate()?;
        BoundDecomposition::compile(self.clone(), goal_layout.clone(), observation_layout.clone())
            .map_err(|e| self.in_file(e))
    }

    /// The names of the subgoals, `None` where a subgoal has none.
    pub fn names(&self) -> impl Iterator<Item = Option<&str>> {
        self.subgoals.iter().map(|s| s.name.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_err(text: &str) -> String {
        Decomposition::from_toml_str(text).unwrap_err().to_string()
    }

    #[test]
    fn parses_every_source_form() {
        let d = Decomposition::from_toml_str(
            r#"
            task = "test"
            [[subgoal]]
            name = "one"
            [subgoal.goal]
            a = "final"
            b = "now"
            c = { now = "x", offset = [1.0, 2] }
            d = { final = "y" }
            e = { observation = "key", offset = [0.5] }
            f = { constant = [0.03, -1] }
            "#,
        )
        .unwrap();
        assert_eq!(d.task.as_deref(), Some("test"));
        let g = &d.subgoals[0].goal;
        assert_eq!(d.subgoals[0].name.as_deref(), Some("one"));
        assert_eq!(g["a"], Source::final_goal());
        assert_eq!(g["b"], Source::now());
        assert_eq!(g["c"], Source::now_of("x").with_offset([1.0, 2.0]));
        assert_eq!(g["d"], Source::final_of("y"));
        assert_eq!(g["e"], Source::observation("key").with_offset([0.5]));
        assert_eq!(g["f"], Source::constant([0.03, -1.0]));
    }

    #[test]
    fn unknown_keys_are_errors_naming_them() {
        let e = parse_err("colour = 1\n[[subgoal]]\ngoal = { a = \"final\" }");
        assert!(e.contains("colour") && e.contains("line 1"), "{e}");
        let e = parse_err("[[subgoal]]\nname = \"x\"\nweight = 2\ngoal = { a = \"final\" }");
        assert!(e.contains("weight") && e.contains("line 3"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = { now = \"b\", ofset = [1.0] } }");
        assert!(e.contains("ofset"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = \"later\" }");
        assert!(e.contains("later"), "{e}");
    }

    #[test]
    fn malformed_sources_are_errors() {
        let e = parse_err("[[subgoal]]\ngoal = { a = { now = \"b\", final = \"c\" } }");
        assert!(e.contains("`now`") && e.contains("`final`"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = { offset = [1.0] } }");
        assert!(e.contains("needs one of"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = { constant = \"high\" } }");
        assert!(e.contains("line 2"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = 3 }");
        assert!(e.contains("source"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = \"now\" }\n[[subgoal]]\n");
        assert!(e.contains("goal"), "{e}");
    }

    #[test]
    fn a_constant_takes_an_offset_too() {
        let d =
            Decomposition::from_toml_str("[[subgoal]]\ngoal = { a = { constant = [1.0], offset = [0.5] } }").unwrap();
        assert_eq!(d.subgoals[0].goal["a"], Source::constant([1.0]).with_offset([0.5]));
    }

    #[test]
    fn empty_and_non_finite_are_errors() {
        assert_eq!(Decomposition::from_toml_str(""), Err(DemoError::NoSubgoals));
        let e = parse_err("[[subgoal]]\nname = \"s\"\ngoal = { a = { constant = [1.0, nan] } }");
        assert!(e.contains("subgoal 0 (`s`)") && e.contains("`a`") && e.contains("NaN"), "{e}");
        let e = parse_err("[[subgoal]]\ngoal = { a = { now = \"b\", offset = [inf] } }");
        assert!(e.contains("subgoal 0") && e.contains("offset") && e.contains("inf"), "{e}");
    }

    #[test]
    fn round_trips_through_toml() {
        let d = Decomposition {
            file: None,
            task: Some("t".into()),
            subgoals: vec![
                Subgoal::new(
                    Some("first"),
                    [
                        ("a", Source::now()),
                        ("b", Source::now_of("a").with_offset([0.5])),
                        ("c", Source::final_goal().with_offset([1.0])),
                        ("d", Source::observation("o")),
                        ("e", Source::constant([2.0])),
                        ("f", Source::constant([2.0]).with_offset([1.0])),
                    ],
                ),
                Subgoal::new(None, [("a", Source::final_goal()), ("b", Source::final_of("b"))]),
            ],
        };
        let text = d.to_toml_string().unwrap();
        assert!(text.contains("offset = [0.5]") && !text.contains("0.500"), "{text}");
        let back = Decomposition::from_toml_str(&text).unwrap();
        // The nameless offset source is written with its own component's name.
        assert_eq!(back.subgoals[0].goal["c"], Source::final_of("c").with_offset([1.0]));
        let mut expected = d.clone();
        expected.subgoals[0].goal.insert("c".into(), Source::final_of("c").with_offset([1.0]));
        assert_eq!(back, expected, "{text}");
    }

    #[test]
    fn display_is_toml() {
        assert_eq!(Source::final_goal().to_string(), "\"final\"");
        assert_eq!(Source::now_of("b").with_offset([0.5, 0.0]).to_string(), "{ now = \"b\", offset = [0.5, 0.0] }");
        assert_eq!(Source::constant([1.0]).to_string(), "{ constant = [1.0] }");
        assert_eq!(Source::constant([1.0]).with_offset([2.0]).to_string(), "{ constant = [1.0], offset = [2.0] }");
        assert_eq!(Source::now().to_string(), "\"now\"");
        assert!(Source::now().with_offset([1.0]).to_string().contains("<this component>"));
        assert_eq!(Source::observation("k").to_string(), "{ observation = \"k\" }");
    }

    #[test]
    fn final_of_itself() {
        assert!(Source::final_goal().is_final_of_itself("a"));
        assert!(Source::final_of("a").with_offset([0.0]).is_final_of_itself("a"));
        assert!(!Source::final_of("b").is_final_of_itself("a"));
        assert!(!Source::final_goal().with_offset([0.1]).is_final_of_itself("a"));
        assert!(!Source::now().is_final_of_itself("a"));
    }
}
