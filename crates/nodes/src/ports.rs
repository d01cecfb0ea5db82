//! Port constructors, input accessors and the parsing of string arguments.

use std::sync::Arc;

use geom::{DVec3, Mesh, Raster};
use scene::node::StaticArg;
use scene::{Port, PortType, Value};

/// A mesh input (must be connected).
pub(crate) fn mesh_port(name: &str) -> Port {
    Port::new(name, PortType::Mesh)
}

/// An image input (must be connected).
pub(crate) fn image_port(name: &str) -> Port {
    Port::new(name, PortType::Image)
}

/// A vector input with a default.
pub(crate) fn vec3_port(name: &str, default: DVec3) -> Port {
    Port { name: name.into(), ty: PortType::Vec3, default: Some(Value::Vec3(default)) }
}

/// The mesh output.
pub(crate) fn mesh_out() -> Vec<Port> {
    vec![Port::new("mesh", PortType::Mesh)]
}

/// Typed access to the evaluated inputs of a node, with errors that name the port.
pub(crate) struct Inputs<'a> {
    pub(crate) ports: &'a [Port],
    pub(crate) values: &'a [Value],
}

impl<'a> Inputs<'a> {
    fn get(&self, i: usize) -> Result<&'a Value, String> {
        self.values.get(i).ok_or_else(|| format!("input {i} is missing"))
    }

    fn name(&self, i: usize) -> &str {
        self.ports.get(i).map_or("?", |p| p.name.as_str())
    }

    /// A finite number.
    pub(crate) fn scalar(&self, i: usize) -> Result<f64, String> {
        match self.get(i)? {
            Value::Scalar(v) if v.is_finite() => Ok(*v),
            Value::Scalar(v) => {
                Err(format!("input `{}` is {v}, not a finite number", self.name(i)))
            }
            other => Err(format!("input `{}` is a {}, not a number", self.name(i), other.ty())),
        }
    }

    /// A finite vector.
    pub(crate) fn vec3(&self, i: usize) -> Result<DVec3, String> {
        match self.get(i)? {
            Value::Vec3(v) if v.is_finite() => Ok(*v),
            Value::Vec3(v) => Err(format!("input `{}` is {v}, not a finite vector", self.name(i))),
            other => Err(format!("input `{}` is a {}, not a vector", self.name(i), other.ty())),
        }
    }

    /// A mesh.
    pub(crate) fn mesh(&self, i: usize) -> Result<&'a Arc<Mesh>, String> {
        match self.get(i)? {
            Value::Mesh(m) => Ok(m),
            other => Err(format!("input `{}` is a {}, not a mesh", self.name(i), other.ty())),
        }
    }

    /// An image.
    pub(crate) fn image(&self, i: usize) -> Result<&'a Arc<Raster>, String> {
        match self.get(i)? {
            Value::Image(m) => Ok(m),
            other => Err(format!("input `{}` is a {}, not an image", self.name(i), other.ty())),
        }
    }
}

/// The input mesh with new positions (same faces), as an output value.
pub(crate) fn with_positions(mesh: &Mesh, positions: Vec<DVec3>) -> Result<Vec<Value>, String> {
    if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {v} of the result is not finite"));
    }
    let mut out = mesh.clone();
    out.positions = positions;
    Ok(vec![Value::Mesh(Arc::new(out))])
}

/// The string arguments.
pub(crate) fn strings(args: &[StaticArg]) -> Vec<&str> {
    args.iter()
        .map(|a| match a {
            StaticArg::Str(s) => s.as_str(),
        })
        .collect()
}

/// Parses `"NxNxN"` (or one number for all axes) as a lattice resolution.
pub(crate) fn parse_resolution(s: &str) -> Option<[usize; 3]> {
    let parts: Vec<&str> = s.split(['x', 'X', '×']).collect();
    let nums: Option<Vec<usize>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    match nums?.as_slice() {
        [n] => Some([*n; 3]),
        [a, b, c] => Some([*a, *b, *c]),
        _ => None,
    }
}

/// A port name from a number: `0.5` → `0_5`, `-0.5` → `m0_5`.
pub(crate) fn number_tag(w: f64) -> String {
    let s = format!("{w}");
    s.replace('-', "m").replace('.', "_")
}

/// Whether `s` is a name the language accepts for a named argument.
pub(crate) fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions_and_tags() {
        assert_eq!(parse_resolution("3x4x5"), Some([3, 4, 5]));
        assert_eq!(parse_resolution("2"), Some([2, 2, 2]));
        assert_eq!(parse_resolution("2x2"), None);
        assert_eq!(parse_resolution("ax2x2"), None);
        assert_eq!(number_tag(0.5), "0_5");
        assert_eq!(number_tag(-0.25), "m0_25");
        assert_eq!(number_tag(2.0), "2");
        assert!(is_ident("smile_2") && !is_ident("2x") && !is_ident("a-b") && !is_ident(""));
    }
}
