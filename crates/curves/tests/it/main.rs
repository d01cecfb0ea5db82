//! Integration tests of inbetween-curves: Blender 4.2 goldens (bpy output committed under
//! tests/data), glTF CUBICSPLINE conversion, and the CLI-facing JSON.

mod blender;
