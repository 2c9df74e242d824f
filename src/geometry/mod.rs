//! The robots' collision geometry as the planner checks it and the testbed simulates it: every
//! link's URDF `<collision>` shapes as parry3d shapes in the link frame. Primitives (box,
//! cylinder, capsule, sphere) as they are; a mesh (STL, Collada, Wavefront OBJ) as the convex
//! hull of its vertices, the shape a dynamic multibody link can carry cheaply, found by
//! `package://`, `file://` or a path relative to its URDF ([`packages`]).
//!
//! Nothing is dropped: a shape that cannot be loaded is an error naming the URDF, the link,
//! the collision's index, the path and what was tried. A robot may be declared without
//! collision shapes on its arm ([`Collision::None`]); its tool keeps its own.
//!
//! Why one hull per mesh: a vendor's collision meshes are one per link and already
//! simplified (a UR's or a Panda's are tube-like shells); the hull adds the volume of the
//! link's concavities, measured per mesh as [`MeshInfo::hull_over_mesh`] and reported, so a
//! link whose hull swallows much is visible. Convex decomposition would follow concave links
//! closer at many times the contact cost; no shipped or tested arm needs it.

pub mod packages;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d::math::Vector;
use parry3d::shape::SharedShape;
use urdf_rs::Geometry;

pub use packages::PackagePaths;

use crate::kinematics::{RobotModel, origin_isometry};

/// Whether a robot's arm collides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Collision {
    /// The URDF's `<collision>` shapes (default).
    #[default]
    Urdf,
    /// None on the arm's links (the tool's stay): for an arm known to stay clear, said in
    /// every report.
    None,
}

/// A shape that cannot be loaded.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}: link `{link}`, collision {index}: {message}", urdf.display())]
pub struct GeometryError {
    /// The URDF file the link comes from.
    pub urdf: PathBuf,
    /// The link.
    pub link: String,
    /// The index of the `<collision>` element in the link.
    pub index: usize,
    /// What is wrong, and what was tried.
    pub message: String,
}

/// What a mesh shape was made from.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshInfo {
    /// The mesh file.
    pub path: PathBuf,
    /// Its vertices.
    pub vertices: usize,
    /// Its triangles.
    pub triangles: usize,
    /// The hull's volume over the mesh's (closed meshes; NaN where the mesh encloses no
    /// volume, as an open shell).
    pub hull_over_mesh: f64,
}

/// One collision shape of a link.
#[derive(Clone)]
pub struct LinkShape {
    /// The link.
    pub link: String,
    /// The index of its `<collision>` element.
    pub index: usize,
    /// True for a link of the tool (probe or gripper), false for the arm's.
    pub tool: bool,
    /// Link from shape (the URDF origin; a cylinder turned Z-up).
    pub link_from_shape: Isometry3<f64>,
    /// The shape.
    pub shape: SharedShape,
    /// A sphere around the shape in the link frame: centre and radius, for a quick reject.
    pub bound: (Point3<f64>, f64),
    /// For a mesh: what it was made from.
    pub mesh: Option<MeshInfo>,
}

impl std::fmt::Debug for LinkShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkShape")
            .field("link", &self.link)
            .field("index", &self.index)
            .field("tool", &self.tool)
            .field("mesh", &self.mesh)
            .finish()
    }
}

/// The links `model`'s tool brings: the descendants of the flange (not a link on a side
/// branch, such as a Panda's fingers beside a flange named at its hand's TCP), by name.
pub fn tool_links(model: &RobotModel) -> Vec<String> {
    let Some(flange) = model.flange.as_deref() else { return Vec::new() };
    let parent = |link: &str| model.robot.joints.iter().find(|j| j.child.link == link).map(|j| j.parent.link.as_str());
    model
        .robot
        .links
        .iter()
        .filter(|l| {
            let mut at = l.name.as_str();
            // bounded by the link count: a URDF is a tree (checked when it was read)
            for _ in 0..model.robot.links.len() {
                match parent(at) {
                    Some(p) if p == flange => return true,
                    Some(p) => at = p,
                    None => return false,
                }
            }
            false
        })
        .map(|l| l.name.clone())
        .collect()
}

/// Every collision shape of `model` (arm and tool), meshes loaded through `packages`.
pub fn collision_shapes(
    model: &RobotModel,
    packages: &PackagePaths,
    collision: Collision,
) -> Result<Vec<LinkShape>, GeometryError> {
    let tool = tool_links(model);
    let mut out = Vec::new();
    for l in &model.robot.links {
        let is_tool = tool.contains(&l.name);
        if collision == Collision::None && !is_tool {
            continue;
        }
        let urdf = if is_tool { model.tool_path.as_deref().unwrap_or(&model.arm_path) } else { &model.arm_path };
        for (k, c) in l.collision.iter().enumerate() {
            let bad =
                |message: String| GeometryError { urdf: urdf.to_path_buf(), link: l.name.clone(), index: k, message };
            let origin = origin_isometry(c.origin.xyz.0, c.origin.rpy.0);
            let positive = |v: f64, what: &str| {
                if v.is_finite() && v > 0.0 { Ok(v) } else { Err(bad(format!("{what} {v} is not a positive length"))) }
            };
            let centre = Point3::from(origin.translation.vector);
            let (shape, link_from_shape, bound, mesh) = match &c.geometry {
                Geometry::Box { size } => {
                    let h = [
                        positive(size[0], "box size")? / 2.0,
                        positive(size[1], "box size")? / 2.0,
                        positive(size[2], "box size")? / 2.0,
                    ];
                    let r = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
                    (SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32), origin, (centre, r), None)
                }
                Geometry::Cylinder { radius, length } => {
                    let (r, h) = (positive(*radius, "cylinder radius")?, positive(*length, "cylinder length")? / 2.0);
                    // parry's cylinder runs along y, the URDF's along z
                    let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
                    let pose = origin * Isometry3::from_parts(nalgebra::Translation3::identity(), turn);
                    (SharedShape::cylinder(h as f32, r as f32), pose, (centre, (r * r + h * h).sqrt()), None)
                }
                Geometry::Capsule { radius, length } => {
                    let (r, h) = (positive(*radius, "capsule radius")?, positive(*length, "capsule length")? / 2.0);
                    (SharedShape::capsule_z(h as f32, r as f32), origin, (centre, r + h), None)
                }
                Geometry::Sphere { radius } => {
                    let r = positive(*radius, "sphere radius")?;
                    (SharedShape::ball(r as f32), origin, (centre, r), None)
                }
                Geometry::Mesh { filename, scale } => {
                    let path = packages.resolve(filename, urdf).map_err(|e| bad(e.to_string()))?;
                    let scale = scale.map_or([1.0; 3], |s| s.0);
                    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
                        return Err(bad(format!("mesh `{filename}`: scale {scale:?} is not a finite, non-zero one")));
                    }
                    let m = load_mesh(&path, scale)
                        .map_err(|e| bad(format!("mesh `{filename}` ({}): {e}", path.display())))?;
                    let points: Vec<Vector> =
                        m.0.iter().map(|p| Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)).collect();
                    let hull = SharedShape::convex_hull(&points).ok_or_else(|| {
                        bad(format!(
                            "mesh `{filename}` ({}): its {} vertices span no volume (flat or degenerate): no convex shape",
                            path.display(),
                            points.len()
                        ))
                    })?;
                    let hull_volume = hull.mass_properties(1.0).mass() as f64;
                    let mesh_volume = closed_volume(&m.0, &m.1);
                    let (lo, hi) = m.0.iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(lo, hi), p| {
                        (
                            [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                            [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                        )
                    });
                    let mid = Point3::new((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0);
                    let r = m.0.iter().map(|p| (Point3::new(p[0], p[1], p[2]) - mid).norm()).fold(0.0, f64::max);
                    let info = MeshInfo {
                        path,
                        vertices: m.0.len(),
                        triangles: m.1.len(),
                        hull_over_mesh: if mesh_volume > 0.0 { hull_volume / mesh_volume } else { f64::NAN },
                    };
                    (hull, origin, (origin * mid, r), Some(info))
                }
            };
            out.push(LinkShape { link: l.name.clone(), index: k, tool: is_tool, link_from_shape, shape, bound, mesh });
        }
    }
    Ok(out)
}

/// A triangle mesh: vertices (m) and triangles (vertex indices).
pub type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Why a mesh file gives no mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The file cannot be read.
    #[error("cannot read: {0}")]
    Read(String),
    /// Not STL, Collada or OBJ (the extension).
    #[error("`.{0}` is not a mesh format the testbed reads (STL, Collada .dae, Wavefront .obj)")]
    Format(String),
    /// The file holds no vertices.
    #[error("the file holds no vertices")]
    Empty,
    /// A vertex is not finite.
    #[error("a vertex is not finite ({0:?})")]
    NotFinite([f64; 3]),
    /// The loader refused it.
    #[error("not a readable {format} file: {reason}")]
    Unreadable {
        /// The format (`STL`).
        format: String,
        /// The loader's reason.
        reason: String,
    },
}

/// A mesh file's vertices (scaled, in metres as the file's units say) and triangles: STL,
/// Collada (its `<unit>` applied, a `Y_UP` or `X_UP` file turned Z-up as ROS's viewers do)
/// or Wavefront OBJ, by content and extension.
pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<Mesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read(e.to_string()))?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    if !matches!(ext.as_str(), "stl" | "dae" | "obj") {
        return Err(MeshError::Format(ext));
    }
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load_from_slice(&bytes, path)
        .map_err(|e| MeshError::Unreadable { format: ext.to_uppercase(), reason: e.to_string() })?;
    // Collada's up axis (mesh-loader applies the unit, not the axis)
    let up = if ext == "dae" {
        let text = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
        if text.contains("<up_axis>Y_UP</up_axis>") {
            'y'
        } else if text.contains("<up_axis>X_UP</up_axis>") {
            'x'
        } else {
            'z'
        }
    } else {
        'z'
    };
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    for m in &scene.meshes {
        let base = vertices.len() as u32;
        for v in &m.vertices {
            let (x, y, z) = (f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
            let (x, y, z) = match up {
                'y' => (x, -z, y),
                'x' => (-z, y, x),
                _ => (x, y, z),
            };
            vertices.push([x * scale[0], y * scale[1], z * scale[2]]);
        }
        faces.extend(m.faces.iter().map(|f| [f[0] + base, f[1] + base, f[2] + base]));
    }
    if vertices.is_empty() {
        return Err(MeshError::Empty);
    }
    if let Some(v) = vertices.iter().find(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(MeshError::NotFinite(*v));
    }
    Ok((vertices, faces))
}

/// The volume a closed triangle mesh encloses (divergence theorem; 0 for an open or
/// inconsistently wound one, whose signed sum is not a volume).
fn closed_volume(v: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    let mut six_v = 0.0;
    for f in faces {
        let [a, b, c] = f.map(|i| v.get(i as usize).copied().unwrap_or([0.0; 3]));
        six_v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    (six_v / 6.0).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube as ASCII STL, with a notch: 12 triangles of the cube.
    fn cube_stl(size: f64) -> String {
        let s = size;
        let quads = [
            ([0., 0., 0.], [0., s, 0.], [s, s, 0.], [s, 0., 0.]),
            ([0., 0., s], [s, 0., s], [s, s, s], [0., s, s]),
            ([0., 0., 0.], [s, 0., 0.], [s, 0., s], [0., 0., s]),
            ([0., s, 0.], [0., s, s], [s, s, s], [s, s, 0.]),
            ([0., 0., 0.], [0., 0., s], [0., s, s], [0., s, 0.]),
            ([s, 0., 0.], [s, s, 0.], [s, s, s], [s, 0., s]),
        ];
        let mut out = String::from("solid cube\n");
        let tri = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            format!(
                "facet normal 0 0 0\nouter loop\nvertex {} {} {}\nvertex {} {} {}\nvertex {} {} {}\nendloop\nendfacet\n",
                a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]
            )
        };
        for (a, b, c, d) in quads {
            out += &tri(a, b, c);
            out += &tri(a, c, d);
        }
        out + "endsolid cube\n"
    }

    #[test]
    fn a_mesh_loads_scaled_and_its_hull_is_its_volume_when_convex() {
        let dir = std::env::temp_dir().join(format!("handclasp-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("cube.stl");
        std::fs::write(&p, cube_stl(1.0)).unwrap();
        let (v, f) = load_mesh(&p, [0.1, 0.2, 0.3]).unwrap();
        assert_eq!(f.len(), 12);
        let hi = v.iter().fold([0.0f64; 3], |m, p| [m[0].max(p[0]), m[1].max(p[1]), m[2].max(p[2])]);
        for (h, want) in hi.iter().zip([0.1, 0.2, 0.3]) {
            assert!((h - want).abs() < 1e-12, "{hi:?}");
        }
        assert!((closed_volume(&v, &f) - 0.006).abs() < 1e-12);
        // not a mesh
        let bad = dir.join("cube.ply");
        std::fs::write(&bad, "ply\n").unwrap();
        assert!(load_mesh(&bad, [1.0; 3]).unwrap_err().to_string().contains("not a mesh format"));
        let junk = dir.join("junk.stl");
        std::fs::write(&junk, "solid x\nfacet oops\n").unwrap();
        assert!(load_mesh(&junk, [1.0; 3]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
