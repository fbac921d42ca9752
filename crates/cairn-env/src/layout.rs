//! Named components of a flat vector (a goal or an observation).

use serde::{Deserialize, Serialize};

use crate::EnvError;

/// One named, contiguous slice of a flat vector.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Component {
    /// Name, unique within its layout (`door`, `block`, `gripper`, ...).
    pub name: String,
    /// Number of entries.
    pub width: usize,
}

/// The names and widths of the components of a flat vector, in order.
///
/// Decompositions, rendering and reports speak in these names, never in indices.
///
/// ```
/// use cairn_env::Layout;
/// let layout = Layout::new([("door", 1), ("block", 3), ("gripper", 3)]).unwrap();
/// assert_eq!(layout.dim(), 7);
/// assert_eq!(layout.range("block").unwrap(), 1..4);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    components: Vec<Component>,
}

impl Layout {
    /// Builds a layout from `(name, width)` pairs.
    ///
    /// # Errors
    /// [`EnvError::InvalidLayout`] when a name repeats, is empty, or a width is zero.
    pub fn new<S: Into<String>>(parts: impl IntoIterator<Item = (S, usize)>) -> Result<Self, EnvError> {
        let mut components: Vec<Component> = Vec::new();
        for (name, width) in parts {
            let name = name.into();
            if name.is_empty() {
                return Err(EnvError::InvalidLayout("a component has an empty name".into()));
            }
            if width == 0 {
                return Err(EnvError::InvalidLayout(format!("component `{name}` has width 0")));
            }
            if components.iter().any(|c| c.name == name) {
                return Err(EnvError::InvalidLayout(format!("component `{name}` appears twice")));
            }
            components.push(Component { name, width });
        }
        Ok(Self { components })
    }

    /// The components, in order.
    #[must_use]
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// Total number of entries.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.components.iter().map(|c| c.width).sum()
    }

    /// The index range of a component, if the layout has it.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<std::ops::Range<usize>> {
        let mut start = 0;
        for c in &self.components {
            if c.name == name {
                return Some(start..start + c.width);
            }
            start += c.width;
        }
        None
    }

    /// The index range of a component.
    ///
    /// # Errors
    /// [`EnvError::UnknownComponent`] naming the component and the known ones.
    pub fn range(&self, name: &str) -> Result<std::ops::Range<usize>, EnvError> {
        self.get(name).ok_or_else(|| EnvError::UnknownComponent {
            name: name.to_string(),
            known: self.names().collect::<Vec<_>>().join(", "),
        })
    }

    /// The component names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.components.iter().map(|c| c.name.as_str())
    }

    /// The slice of `vector` that holds component `name`.
    ///
    /// # Errors
    /// [`EnvError::UnknownComponent`], or [`EnvError::GoalLength`] when `vector` does not have [`Layout::dim`] entries.
    pub fn slice<'a>(&self, vector: &'a [f32], name: &str) -> Result<&'a [f32], EnvError> {
        if vector.len() != self.dim() {
            return Err(EnvError::GoalLength { expected: self.dim(), got: vector.len() });
        }
        Ok(&vector[self.range(name)?])
    }
}

impl std::fmt::Display for Layout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, c) in self.components.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{}: {}", c.name, c.width)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_follow_the_order() {
        let l = Layout::new([("a", 2), ("b", 1), ("c", 3)]).unwrap();
        assert_eq!(l.range("a").unwrap(), 0..2);
        assert_eq!(l.range("b").unwrap(), 2..3);
        assert_eq!(l.range("c").unwrap(), 3..6);
        assert_eq!(l.dim(), 6);
        assert_eq!(l.to_string(), "a: 2, b: 1, c: 3");
    }

    #[test]
    fn bad_layouts_are_errors() {
        assert!(matches!(Layout::new([("a", 0)]), Err(EnvError::InvalidLayout(_))));
        assert!(matches!(Layout::new([("a", 1), ("a", 2)]), Err(EnvError::InvalidLayout(_))));
        assert!(matches!(Layout::new([("", 1)]), Err(EnvError::InvalidLayout(_))));
    }

    #[test]
    fn unknown_component_names_the_known_ones() {
        let l = Layout::new([("door", 1), ("block", 3)]).unwrap();
        let err = l.range("lid").unwrap_err().to_string();
        assert!(err.contains("lid") && err.contains("door, block"), "{err}");
        assert!(l.slice(&[0.0; 3], "door").is_err());
        assert_eq!(l.slice(&[9.0, 1.0, 2.0, 3.0], "block").unwrap(), &[1.0, 2.0, 3.0]);
    }
}
