//! A robot's geometry in a recording: its collision primitives, or its visual meshes where
//! Rerun shows them all, each a static child of its link's entity, and its true base frame.

use std::path::Path;

use nalgebra::Isometry3;

use super::{LOG, Recorder, RobotDrawing, VisualMesh, transform};

impl Recorder {
    /// Logs a robot's geometry (static, a child of each link's entity under `d.path`) and its
    /// true base frame; `bodies`, when given, limits it to the links the testbed simulates.
    pub fn log_robot_geometry(
        &mut self,
        d: &RobotDrawing<'_>,
        model: &crate::kinematics::RobotModel,
        bodies: Option<&std::collections::HashSet<String>>,
        packages: &crate::geometry::PackagePaths,
        truth_base: &Isometry3<f64>,
    ) {
        let base = d.path;
        let color = rerun::Color::from_rgb(d.color[0], d.color[1], d.color[2]);
        let tools = crate::geometry::tool_links(model);
        let (arm_path, tool_path) = (model.arm_path.clone(), model.tool_path.clone());
        let links: Vec<urdf_rs::Link> = model.robot.links.clone();
        let truth_base = *truth_base;
        let label = d.label;
        // formats Rerun's Asset3D shows
        let shown = |p: &Path| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "stl" | "obj" | "glb" | "gltf"))
        };
        let mut not_shown: Vec<String> = Vec::new();
        for link in links {
            if bodies.is_some_and(|b| !b.contains(&link.name)) {
                continue;
            }
            let urdf = if tools.contains(&link.name) {
                tool_path.clone().unwrap_or(arm_path.clone())
            } else {
                arm_path.clone()
            };
            // a mesh link is drawn by its visual meshes where Rerun shows them all; else by its
            // collision shapes (said once per robot)
            let visual_meshes: Vec<VisualMesh> = link
                .visual
                .iter()
                .enumerate()
                .filter_map(|(i, v)| match &v.geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => Some((
                        i,
                        crate::kinematics::origin_isometry(v.origin.xyz.0, v.origin.rpy.0),
                        packages.resolve(filename, &urdf).unwrap_or_else(|_| std::path::PathBuf::from(filename)),
                        scale.map(|s| s.0),
                    )),
                    _ => None,
                })
                .collect();
            let collision_mesh = link.collision.iter().any(|c| matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }));
            if collision_mesh && !visual_meshes.is_empty() {
                if let Some((_, _, p, _)) = visual_meshes.iter().find(|(_, _, p, _)| !(p.is_file() && shown(p))) {
                    not_shown.push(format!(
                        "{} ({})",
                        link.name,
                        if p.is_file() { "a format Rerun cannot show" } else { "not found" }
                    ));
                } else {
                    for (i, origin, file, scale) in visual_meshes {
                        let path = format!("{base}/{}/visual_{i}", link.name);
                        self.try_log(|rec| {
                            let mut t = transform(&origin);
                            if let Some(s) = scale {
                                t = t.with_scale([s[0] as f32, s[1] as f32, s[2] as f32]);
                            }
                            rec.log_static(path.as_str(), &t)?;
                            rec.log_static(path.as_str(), &rerun::Asset3D::from_file_path(&file)?)?;
                            Ok(())
                        });
                    }
                    continue;
                }
            }
            for (i, c) in link.collision.iter().enumerate() {
                let path = format!("{base}/{}/collision_{i}", link.name);
                let origin = crate::kinematics::origin_isometry(c.origin.xyz.0, c.origin.rpy.0);
                let geometry = c.geometry.clone();
                let mesh_file = match &geometry {
                    urdf_rs::Geometry::Mesh { filename, .. } => Some(packages.resolve(filename, &urdf)),
                    _ => None,
                };
                self.try_log(|rec| {
                    rec.log_static(path.as_str(), &transform(&origin))?;
                    let logged: rerun::RecordingStreamResult<()> = match geometry {
                        urdf_rs::Geometry::Box { size } => rec.log_static(
                            path.as_str(),
                            &rerun::Boxes3D::from_half_sizes([[
                                size[0] as f32 / 2.0,
                                size[1] as f32 / 2.0,
                                size[2] as f32 / 2.0,
                            ]])
                            .with_colors([color])
                            .with_fill_mode(rerun::FillMode::Solid),
                        ),
                        urdf_rs::Geometry::Cylinder { radius, length } => rec.log_static(
                            path.as_str(),
                            &rerun::Cylinders3D::from_lengths_and_radii([length as f32], [radius as f32])
                                .with_colors([color])
                                .with_fill_mode(rerun::FillMode::Solid),
                        ),
                        urdf_rs::Geometry::Capsule { radius, length } => rec.log_static(
                            path.as_str(),
                            &rerun::Capsules3D::from_lengths_and_radii([length as f32], [radius as f32])
                                .with_colors([color]),
                        ),
                        urdf_rs::Geometry::Sphere { radius } => rec.log_static(
                            path.as_str(),
                            &rerun::Ellipsoids3D::from_radii([radius as f32])
                                .with_colors([color])
                                .with_fill_mode(rerun::FillMode::Solid),
                        ),
                        urdf_rs::Geometry::Mesh { filename, .. } => match mesh_file {
                            // the testbed loaded it (or refused the run): the file is there
                            Some(Ok(p)) if shown(&p) => rec.log_static(path.as_str(), &rerun::Asset3D::from_file_path(&p)?),
                            _ => rec.log_static(
                                LOG,
                                &rerun::TextLog::new(format!(
                                    "collision mesh `{filename}` of link {} is in a format Rerun cannot show: not drawn",
                                    link.name
                                ))
                                .with_level(rerun::TextLogLevel::WARN),
                            ),
                        },
                    };
                    Ok(logged?)
                });
            }
        }
        if !not_shown.is_empty() {
            let text = format!(
                "robot {label}: visual meshes not drawn, its collision meshes instead: {}",
                not_shown.join(", ")
            );
            self.try_log(|rec| {
                rec.log_static(LOG, &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO))?;
                Ok(())
            });
        }
        let truth = d.truth.to_string();
        self.try_log(|rec| {
            rec.log_static(truth.as_str(), &transform(&truth_base))?;
            rec.log_static(format!("{truth}/axes"), &rerun::TransformAxes3D::new(0.2))?;
            Ok(())
        });
    }
}
