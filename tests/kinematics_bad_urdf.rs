//! Bad URDFs: each error names the link or joint at fault, and nothing panics.

use std::path::Path;

use handclasp::kinematics::{ChainSpec, RobotModel, parse_urdf};

fn urdf(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<robot name=\"bad\">\n{body}</robot>\n")
}

fn link(n: &str) -> String {
    format!("<link name=\"{n}\"/>\n")
}

fn joint(n: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        "<joint name=\"{n}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n"
    )
}

fn model(text: &str, tip: Option<&str>) -> Result<RobotModel, String> {
    let robot = parse_urdf(text, Path::new("bad.urdf")).map_err(|e| e.to_string())?;
    RobotModel::from_parts(
        robot,
        Path::new("bad.urdf"),
        None,
        &ChainSpec { tip: tip.map(String::from), ..Default::default() },
    )
    .map_err(|e| e.to_string())
}

#[test]
fn missing_parent_link_is_named() {
    let t = urdf(&(link("a") + &link("b") + &joint("j1", "revolute", "ghost", "b")));
    let e = model(&t, None).unwrap_err();
    assert_eq!(e, "bad: joint `j1` names parent link `ghost`, which is not defined");
}

#[test]
fn loop_is_named() {
    let t = urdf(
        &(link("a")
            + &link("b")
            + &link("c")
            + &joint("j1", "revolute", "b", "c")
            + &joint("j2", "revolute", "c", "b")),
    );
    let e = model(&t, None).unwrap_err();
    assert!(e.starts_with("bad: the joints form a loop through link"), "{e}");
}

#[test]
fn two_parents_are_named() {
    let t = urdf(&(link("a") + &link("b") + &joint("j1", "revolute", "a", "b") + &joint("j2", "fixed", "a", "b")));
    assert_eq!(model(&t, None).unwrap_err(), "bad: link `b` is the child of two joints, `j1` and `j2`");
}

#[test]
fn unknown_joint_type_is_named_with_its_line() {
    let t = urdf(&(link("a") + &link("b") + &joint("j1", "helical", "a", "b")));
    let e = model(&t, None).unwrap_err();
    assert!(e.starts_with("bad.urdf:5: joint `j1` has unknown type `helical`"), "{e}");
}

#[test]
fn floating_joint_cannot_be_in_a_chain() {
    let t = urdf(&(link("a") + &link("b") + &joint("free", "floating", "a", "b")));
    assert_eq!(
        model(&t, Some("b")).unwrap_err(),
        "bad: joint `free` is floating: only revolute, continuous, prismatic and fixed joints form a chain"
    );
}

#[test]
fn no_path_and_unknown_tip_are_named() {
    let t = urdf(
        &(link("a")
            + &link("b")
            + &link("c")
            + &joint("j1", "revolute", "a", "b")
            + &joint("j2", "revolute", "a", "c")),
    );
    let e = model(&t, Some("nowhere")).unwrap_err();
    assert!(e.starts_with("bad: no link named `nowhere`"), "{e}");
    // two moving leaves: the tip must be named
    let e = model(&t, None).unwrap_err();
    assert!(e.contains("cannot choose the tip link") && e.contains("b, c"), "{e}");
    // base on a moving side branch
    let robot = parse_urdf(&t, Path::new("bad.urdf")).unwrap();
    let e = RobotModel::from_parts(
        robot,
        Path::new("bad.urdf"),
        None,
        &ChainSpec { base: Some("c".into()), tip: Some("b".into()), ..Default::default() },
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("bad: no chain from `c` to `b`: joint `j2`"), "{e}");
}

#[test]
fn malformed_xml_is_an_error_naming_the_file() {
    let e = parse_urdf("<robot name=\"x\"><link name=\"a\">", Path::new("broken.urdf")).unwrap_err().to_string();
    assert!(e.starts_with("broken.urdf: invalid URDF"), "{e}");
    let e = parse_urdf("<robot name=\"x\"></robot>", Path::new("empty.urdf")).unwrap_err().to_string();
    assert!(e.starts_with("empty.urdf: invalid URDF"), "{e}");
}

#[test]
fn absent_meshes_do_not_matter_for_kinematics() {
    let mesh =
        "<link name=\"a\"><visual><geometry><mesh filename=\"package://nowhere/a.stl\"/></geometry></visual></link>\n";
    let t = urdf(&(mesh.to_string() + &link("b") + &joint("j1", "revolute", "a", "b")));
    let m = model(&t, None).unwrap();
    assert_eq!(m.chain.dof(), 1);
}

#[test]
fn bad_axis_is_named() {
    let t = urdf(&(link("a") + &link("b") + &joint("j1", "revolute", "a", "b").replace("0 0 1", "0 0 0")));
    let e = model(&t, None).unwrap_err();
    assert!(e.starts_with("bad: joint `j1`: axis"), "{e}");
}
