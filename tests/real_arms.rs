//! Robots as vendors publish them (`scenes/real_arms.toml`: a UR5 and a 7-joint xArm 7 from
//! `robots/example-robot-data`, STL collision meshes named by `package://`): their meshes
//! collide in the testbed as the project's primitive arms do, they plan and run with designed
//! clasps, and what cannot be loaded is refused by name.

use std::path::{Path, PathBuf};
use std::process::Command;

use handclasp::scene::load_scene;
use handclasp::sim::Cell;

use crate::cli_calibrate::{handclasp, scratch};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// After the first steps of a cell built from `scene` with `set`: whether the arms touched, or
/// how the simulation failed.
fn first_steps(scene: &Path, set: &[(&str, &str)]) -> Result<bool, String> {
    // (the simulation's refusal as it reads)
    let o: Vec<(String, String)> = set.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let scene = load_scene(scene, &o).unwrap();
    let mut cell = Cell::new(&handclasp::sim::SimSettings::of(&scene)).unwrap();
    let mut touched = false;
    for _ in 0..3 {
        cell.step().map_err(|d| d.to_string())?;
        touched |= cell.arm_collision();
    }
    Ok(touched)
}

#[test]
fn a_mesh_arm_placed_through_the_other_collides_as_a_primitive_one_does() {
    let dir = scratch("real-arms-through");
    let steps = |scene: &Path, x: f64| {
        let place = format!("{{ xyz_m = [{x}, 0.0, 0.0], rpy_deg = [0.0, 0.0, 180.0] }}");
        first_steps(scene, &[("robots.b.world_from_base", place.as_str())])
    };
    let (primitive, mesh) = (Path::new("scenes/default.toml"), Path::new("scenes/real_arms.toml"));
    // B's base 0.3 m from A's, both at home: the arms pass through each other, and touch
    assert_eq!(steps(primitive, 0.3), Ok(true), "primitive arms");
    assert_eq!(steps(mesh, 0.3), Ok(true), "mesh arms (convex hulls)");
    // 0.1 m: buried in each other, both blow apart at the first step, refused as diverged
    assert!(steps(primitive, 0.1).unwrap_err().contains("diverged at t = 0.004 s"));
    assert!(steps(mesh, 0.1).unwrap_err().contains("diverged at t = 0.004 s"));
    // declared without collisions, the mesh arm passes through (its tool is far above)
    let none = real_arms_copy(&dir, "base_link = \"base\"", "base_link = \"base\"\ncollision = \"none\"");
    assert_eq!(steps(&none, 0.3), Ok(false));
    // and where the scene places them, apart
    assert_eq!(first_steps(mesh, &[]), Ok(false));
}

#[test]
fn the_real_arms_plan_and_run_with_designed_clasps() {
    let dir = scratch("real-arms");
    let o = handclasp(&[
        "run",
        "scenes/real_arms.toml",
        "--set",
        "clasps.plan=\"d-optimal\"",
        "--set",
        "clasps.count=6",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", stderr(&o));
    assert!(out.contains("6 clasps, 0 failed"), "{out}");
    // every report says how the meshes are simulated
    assert!(out.contains("robot A: 7 collision meshes simulated as their convex hulls"), "{out}");
    assert!(out.contains("robot B: 8 collision meshes simulated as their convex hulls"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(v["geometry"].as_array().unwrap().len(), 2);
    // B has 7 joints, and A's chain starts at the UR's controller frame `base`
    let header = std::fs::read_to_string(dir.join("readings.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert_eq!(header.matches(",b.").count(), 7, "{header}");
    let none = real_arms_copy(&dir, "base_link = \"base\"", "base_link = \"base\"\ncollision = \"none\"");
    let o = handclasp(&["run", none.to_str().unwrap(), "--set", "clasps.count=4", "--out", dir.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", stderr(&o));
    assert!(out.contains("robot A: simulated WITHOUT collision shapes on its arm"), "{out}");
}

/// `scenes/real_arms.toml` copied to `dir`, its paths absolute, with `from` replaced by `to`.
fn real_arms_copy(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string("scenes/real_arms.toml").unwrap();
    assert!(text.contains(from));
    let robots = std::fs::canonicalize("robots").unwrap();
    let text = text.replace(from, to).replace("\"../robots", &format!("\"{}", robots.display()));
    let p = dir.join("real_arms.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_mesh_not_found_is_refused_by_name_and_found_through_ament_or_ros_package_path() {
    let dir = scratch("real-arms-packages");
    let scene = real_arms_copy(&dir, "package_paths = [\"../robots\"]", "");
    let run = |env: &[(&str, &str)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_handclasp"));
        c.args(["plan", scene.to_str().unwrap(), "--count", "4", "--out", dir.join("p.csv").to_str().unwrap()]);
        c.env_remove("AMENT_PREFIX_PATH").env_remove("ROS_PACKAGE_PATH");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("ur5_robot.urdf: link `base_link`, collision 0: `package://example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl`: package `example-robot-data` not found"),
        "{e}"
    );
    // ROS 2's install prefix: <prefix>/share/example-robot-data
    let prefix = dir.join("install");
    std::fs::create_dir_all(prefix.join("share")).unwrap();
    let link = prefix.join("share/example-robot-data");
    if !link.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("robots/example-robot-data").unwrap(), &link).unwrap();
    }
    let o = run(&[("AMENT_PREFIX_PATH", prefix.to_str().unwrap())]);
    assert!(o.status.success(), "{}", stderr(&o));
    // and ROS 1's package path: a folder holding packages, each found by its package.xml
    let pkg = dir.join("ws/src/vendor/erd");
    std::fs::create_dir_all(&pkg).unwrap();
    let robots = pkg.join("robots");
    if !robots.exists() {
        std::os::unix::fs::symlink(std::fs::canonicalize("robots/example-robot-data/robots").unwrap(), &robots)
            .unwrap();
    }
    let ws = dir.join("ws/src");
    let o = run(&[("ROS_PACKAGE_PATH", ws.to_str().unwrap())]);
    assert_eq!(o.status.code(), Some(2), "no package.xml names it yet: {}", stderr(&o));
    assert!(stderr(&o).contains("(ROS_PACKAGE_PATH)"), "{}", stderr(&o));
    std::fs::write(pkg.join("package.xml"), "<package format=\"3\"><name>example-robot-data</name></package>\n")
        .unwrap();
    let o = run(&[("ROS_PACKAGE_PATH", ws.to_str().unwrap())]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_xacro_file_is_refused_with_the_command_that_expands_it() {
    let dir = scratch("xacro");
    let p = dir.join("arm.urdf");
    std::fs::write(
        &p,
        "<?xml version=\"1.0\"?>\n<robot name=\"arm\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  \
         <xacro:property name=\"d1\" value=\"0.16\"/>\n  <link name=\"base\"/>\n  <link name=\"l1\"/>\n  \
         <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/>\
         <origin xyz=\"0 0 ${d1}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n</robot>\n",
    )
    .unwrap();
    let o = handclasp(&["fk", "--urdf", p.to_str().unwrap(), "--q", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("this is a xacro file, not URDF") && stderr(&o).contains("xacro"), "{}", stderr(&o));
    // an expanded file keeps the namespace and xacro's comments: it loads
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("<xacro:property name=\"d1\" value=\"0.16\"/>", "<!-- ${d1} was 0.16 -->")
        .replace("${d1}", "0.16");
    std::fs::write(&p, text).unwrap();
    let o = handclasp(&["fk", "--urdf", p.to_str().unwrap(), "--q", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_arm_without_tool0_takes_its_tool_on_the_flange_named() {
    // the xArm 7 has no tool0: its one moving leaf is link_eef, named or not
    let xarm = "robots/example-robot-data/robots/xarm_description/urdf/xarm7.urdf";
    let q = "0,0,0,0,0,0,0";
    let named = handclasp(&["fk", "--urdf", xarm, "--tool", "robots/gripper.urdf", "--flange", "link_eef", "--q", q]);
    assert!(named.status.success(), "{}", stderr(&named));
    let found = handclasp(&["fk", "--urdf", xarm, "--tool", "robots/gripper.urdf", "--q", q]);
    assert_eq!(named.stdout, found.stdout);
    // the default is said, the named one is not
    assert!(
        stderr(&found).contains("the tool is mounted on `link_eef`, the arm's one moving leaf"),
        "{}",
        stderr(&found)
    );
    assert!(!stderr(&named).contains("mounted on"));
    // a link that is not there is named, with the links there are
    let o = handclasp(&["fk", "--urdf", xarm, "--tool", "robots/gripper.urdf", "--flange", "flange", "--q", q]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("flange") && stderr(&o).contains("link_eef"), "{}", stderr(&o));
}

#[test]
fn a_description_with_a_stray_link_loads_with_a_note() {
    // as published descriptions carry them: a fixed `world` root (the xArm's, kept: it holds
    // the arm) and an orphan an unexpanded macro named (dropped, and said)
    let dir = scratch("stray");
    let xarm = std::fs::read_to_string("robots/example-robot-data/robots/xarm_description/urdf/xarm7.urdf").unwrap();
    let p = dir.join("xarm7.urdf");
    std::fs::write(&p, xarm.replace("</robot>", "  <link name=\"${prefix}link_eef\"/>\n</robot>")).unwrap();
    let o = handclasp(&["fk", "--urdf", p.to_str().unwrap(), "--q", "0,0,0,0,0,0,0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("link `${prefix}link_eef` is joined to nothing"), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("world -> link_eef (7 joints)"));
    // a stray that is joined to something is no leftover: two roots stay an error
    let two = xarm.replace("</robot>", "  <link name=\"x\"/><link name=\"y\"/><joint name=\"xy\" type=\"fixed\"><parent link=\"x\"/><child link=\"y\"/></joint>\n</robot>");
    std::fs::write(&p, two).unwrap();
    let o = handclasp(&["fk", "--urdf", p.to_str().unwrap(), "--q", "0,0,0,0,0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("expected one root link, found 2"), "{}", stderr(&o));
}

#[test]
fn an_arms_own_joint_off_the_chain_is_held_not_taken_for_a_gripper_finger() {
    // a UR5e with a slide of its own on its last link, beside the flange (as a Panda's hand
    // fingers are beside a flange named at its TCP): not the chain's, not the tool's
    let dir = scratch("held-joint");
    let urdf = std::fs::read_to_string("robots/ur5e.urdf").unwrap().replace(
        "</robot>",
        "  <joint name=\"hand_slide\" type=\"prismatic\"><parent link=\"wrist_3_link\"/><child link=\"hand_slider\"/>\
         <origin xyz=\"0.06 0 -0.02\" rpy=\"0 0 0\"/><axis xyz=\"1 0 0\"/>\
         <limit lower=\"-0.05\" upper=\"0.05\" effort=\"10\" velocity=\"0.1\"/></joint>\n  \
         <link name=\"hand_slider\"><inertial><mass value=\"0.1\"/>\
         <inertia ixx=\"1e-5\" iyy=\"1e-5\" izz=\"1e-5\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n</robot>",
    );
    std::fs::write(dir.join("ur5e_slide.urdf"), urdf).unwrap();
    let robots = std::fs::canonicalize("robots").unwrap();
    let scene = std::fs::read_to_string("scenes/default.toml")
        .unwrap()
        .replace("\"../robots/ur5e.urdf\"", &format!("\"{}\"", dir.join("ur5e_slide.urdf").display()))
        .replace("\"../robots/", &format!("\"{}/", robots.display()));
    let path = dir.join("slide.toml");
    std::fs::write(&path, scene).unwrap();
    let scene = load_scene(&path, &[]).unwrap();
    let mut cell = Cell::new(&handclasp::sim::SimSettings::of(&scene)).unwrap();
    assert!(cell.a().fingers().is_empty(), "robot A has no gripper fingers");
    let slide = cell.a().sim.dofs["hand_slide"];
    // 1 s with the wrist turning the slide through gravity's direction: held at 0 within
    // what its servo (8000 N/m) lets 0.1 kg sag, 0.12 mm
    for _ in 0..240 {
        cell.step().unwrap();
    }
    let at = cell.a().sim.coord(cell.physics(), &slide);
    assert!(at.abs() < 0.5e-3, "the slide moved to {at} m");
    // and the cell clasps as before
    let o = handclasp(&[
        "run",
        path.to_str().unwrap(),
        "--set",
        "clasps.count=4",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}
