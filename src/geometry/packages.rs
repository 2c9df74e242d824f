//! Mesh references as ROS resolves them: `package://PKG/REST` through the package
//! directories given (a scene's `package_paths`, `--package-path`), then ROS 2's
//! `AMENT_PREFIX_PATH` (`<prefix>/share/PKG`), then ROS 1's `ROS_PACKAGE_PATH` (directories
//! holding packages, each found by its `package.xml`); `file://PATH`; and a plain path,
//! relative to the URDF's folder.

use std::path::{Path, PathBuf};

/// A mesh URI that names no file, or a package folder that is not there.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PackageError {
    /// `package://` without a package and a path.
    #[error("`{0}`: a package URI is package://PACKAGE/PATH")]
    PackageUri(String),
    /// The package was not found with that file: every place searched.
    #[error(
        "`{uri}`: package `{package}` not found with that file; searched {}. Name its folder with the scene's \
         `package_paths` or --package-path",
        if searched.is_empty() {
            "nothing (no package paths given, AMENT_PREFIX_PATH and ROS_PACKAGE_PATH unset)".to_string()
        } else {
            searched.join(", ")
        }
    )]
    NotFound {
        /// The URI.
        uri: String,
        /// Its package.
        package: String,
        /// Every place looked at.
        searched: Vec<String>,
    },
    /// A `file://` URI or a path that names no file.
    #[error("`{uri}`: {how} `{}`, which is not a file", path.display())]
    NotAFile {
        /// The URI.
        uri: String,
        /// How it was read (`file URI names`, `a path relative to the URDF gives`).
        how: &'static str,
        /// The path it gave.
        path: PathBuf,
    },
    /// Another URI scheme.
    #[error("`{0}`: only package://, file:// and plain paths name a mesh here")]
    Scheme(String),
    /// A `--package-path` that is not a folder.
    #[error("--package-path {}: not a folder", .0.display())]
    NotAFolder(PathBuf),
}

/// Where `package://` URIs are looked for, before the environment's ROS paths.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackagePaths {
    /// Directories, searched first and in order: each a package itself, a folder of packages,
    /// or an install prefix (`share/PKG`).
    pub dirs: Vec<PathBuf>,
    /// ROS 2's `AMENT_PREFIX_PATH` (read from the environment by [`PackagePaths::with_env`]).
    pub ament_prefix_path: Option<String>,
    /// ROS 1's `ROS_PACKAGE_PATH`.
    pub ros_package_path: Option<String>,
}

/// How deep a `ROS_PACKAGE_PATH` entry is crawled for `package.xml` files (as `rospack`
/// does, bounded).
const CRAWL_DEPTH: usize = 6;

impl PackagePaths {
    /// `dirs`, then the environment's `AMENT_PREFIX_PATH` and `ROS_PACKAGE_PATH`.
    pub fn with_env(dirs: Vec<PathBuf>) -> PackagePaths {
        PackagePaths {
            dirs,
            ament_prefix_path: std::env::var("AMENT_PREFIX_PATH").ok(),
            ros_package_path: std::env::var("ROS_PACKAGE_PATH").ok(),
        }
    }

    /// The file `uri` names, as seen from the URDF at `urdf`. A miss names every place
    /// searched.
    pub fn resolve(&self, uri: &str, urdf: &Path) -> Result<PathBuf, PackageError> {
        let here = urdf.parent().unwrap_or(Path::new("."));
        let found = |p: PathBuf, how: &'static str| {
            if p.is_file() { Ok(p) } else { Err(PackageError::NotAFile { uri: uri.into(), how, path: p }) }
        };
        if let Some(rest) = uri.strip_prefix("package://") {
            let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
            if pkg.is_empty() || rel.is_empty() {
                return Err(PackageError::PackageUri(uri.into()));
            }
            let mut searched = Vec::new();
            for d in self.candidates(pkg, &mut searched) {
                let p = d.join(rel);
                if p.is_file() {
                    return Ok(p);
                }
                searched.push(format!("{} (package found, no such file)", p.display()));
            }
            return Err(PackageError::NotFound { uri: uri.into(), package: pkg.into(), searched });
        }
        if let Some(rest) = uri.strip_prefix("file://") {
            let p = PathBuf::from(rest);
            return found(if p.is_absolute() { p } else { here.join(p) }, "file URI names");
        }
        if uri.contains("://") {
            return Err(PackageError::Scheme(uri.into()));
        }
        let p = PathBuf::from(uri);
        found(if p.is_absolute() { p } else { here.join(p) }, "a path relative to the URDF gives")
    }

    /// The directories that may be package `pkg`, in precedence order; every place looked at
    /// is added to `searched`.
    fn candidates(&self, pkg: &str, searched: &mut Vec<String>) -> Vec<PathBuf> {
        let mut out = Vec::new();
        for d in &self.dirs {
            let mut any = false;
            if package_name(d).as_deref() == Some(pkg)
                || (d.file_name().and_then(|n| n.to_str()) == Some(pkg) && d.is_dir())
            {
                out.push(d.clone());
                any = true;
            }
            for sub in [d.join(pkg), d.join("share").join(pkg)] {
                if sub.is_dir() {
                    out.push(sub);
                    any = true;
                }
            }
            if !any {
                searched.push(format!("{} (--package-path / package_paths)", d.display()));
            }
        }
        if let Some(ament) = &self.ament_prefix_path {
            for prefix in ament.split(':').filter(|p| !p.is_empty()) {
                let d = Path::new(prefix).join("share").join(pkg);
                if d.is_dir() {
                    out.push(d);
                } else {
                    searched.push(format!("{} (AMENT_PREFIX_PATH)", d.display()));
                }
            }
        }
        if let Some(ros) = &self.ros_package_path {
            for root in ros.split(':').filter(|p| !p.is_empty()) {
                let before = out.len();
                crawl(Path::new(root), pkg, CRAWL_DEPTH, &mut out);
                if out.len() == before {
                    searched.push(format!("{root} (ROS_PACKAGE_PATH)"));
                }
            }
        }
        out
    }
}

/// Puts `dirs` (a command's `--package-path`) before the folders `paths` holds; a folder that is
/// not there is an error naming it.
pub fn prepend(paths: &mut PackagePaths, dirs: &[PathBuf]) -> Result<(), PackageError> {
    if let Some(d) = dirs.iter().find(|d| !d.is_dir()) {
        return Err(PackageError::NotAFolder(d.clone()));
    }
    paths.dirs.splice(0..0, dirs.iter().cloned());
    Ok(())
}

/// The `<name>` in `dir/package.xml`, if there is one.
fn package_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let start = text.find("<name>")? + "<name>".len();
    let end = start + text[start..].find("</name>")?;
    Some(text[start..end].trim().to_string())
}

/// Folders below `dir` (itself included) whose `package.xml` names `pkg`; a package's own
/// folder is not crawled further, as `rospack` does.
fn crawl(dir: &Path, pkg: &str, depth: usize, out: &mut Vec<PathBuf>) {
    if dir.join("package.xml").is_file() {
        if package_name(dir).as_deref() == Some(pkg) {
            out.push(dir.to_path_buf());
        }
        return;
    }
    if depth == 0 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut subs: Vec<PathBuf> = entries.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_dir()).collect();
    subs.sort();
    for s in subs {
        crawl(&s, pkg, depth - 1, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_package_uri_resolves_by_each_route_and_a_miss_names_the_places() {
        let root = std::env::temp_dir().join(format!("handclasp-pkg-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        // an install prefix (ROS 2), a source workspace (ROS 1), a plain folder
        let prefix = root.join("install");
        std::fs::create_dir_all(prefix.join("share/arm_a/meshes")).unwrap();
        std::fs::write(prefix.join("share/arm_a/meshes/l.stl"), "x").unwrap();
        let ws = root.join("ws/src/deep/arm_b_pkg");
        std::fs::create_dir_all(ws.join("meshes")).unwrap();
        std::fs::write(ws.join("package.xml"), "<package><name> arm_b </name></package>").unwrap();
        std::fs::write(ws.join("meshes/l.stl"), "x").unwrap();
        let given = root.join("mine/arm_c");
        std::fs::create_dir_all(given.join("m")).unwrap();
        std::fs::write(given.join("m/l.stl"), "x").unwrap();
        let urdf = root.join("robot.urdf");
        let paths = PackagePaths {
            dirs: vec![root.join("mine")],
            ament_prefix_path: Some(prefix.display().to_string()),
            ros_package_path: Some(root.join("ws/src").display().to_string()),
        };
        assert_eq!(
            paths.resolve("package://arm_a/meshes/l.stl", &urdf).unwrap(),
            prefix.join("share/arm_a/meshes/l.stl")
        );
        assert_eq!(paths.resolve("package://arm_b/meshes/l.stl", &urdf).unwrap(), ws.join("meshes/l.stl"));
        assert_eq!(paths.resolve("package://arm_c/m/l.stl", &urdf).unwrap(), given.join("m/l.stl"));
        // the given folders take precedence over the environment
        std::fs::create_dir_all(root.join("mine/arm_a/meshes")).unwrap();
        std::fs::write(root.join("mine/arm_a/meshes/l.stl"), "y").unwrap();
        assert_eq!(paths.resolve("package://arm_a/meshes/l.stl", &urdf).unwrap(), root.join("mine/arm_a/meshes/l.stl"));
        // file:// and relative paths
        assert_eq!(
            paths.resolve(&format!("file://{}", ws.join("meshes/l.stl").display()), &urdf).unwrap(),
            ws.join("meshes/l.stl")
        );
        assert_eq!(paths.resolve("mine/arm_c/m/l.stl", &urdf).unwrap(), root.join("mine/arm_c/m/l.stl"));
        // a miss names every place searched
        let e = paths.resolve("package://arm_z/x.stl", &urdf).unwrap_err().to_string();
        assert!(e.contains("package `arm_z` not found"), "{e}");
        assert!(
            e.contains("(--package-path / package_paths)")
                && e.contains("(AMENT_PREFIX_PATH)")
                && e.contains("(ROS_PACKAGE_PATH)"),
            "{e}"
        );
        let e = paths.resolve("package://arm_a/meshes/none.stl", &urdf).unwrap_err().to_string();
        assert!(e.contains("package found, no such file"), "{e}");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
