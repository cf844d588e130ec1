use super::*;

fn rabbit_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/rabbit.toml"
    ))
    .unwrap()
}

/// `assets/robots/rabbit.toml` is thesis Table 2.1 to the bit, with the thesis' saturation.
#[test]
fn the_rabbit_file_is_table_2_1_exactly() {
    let robot = Robot::from_toml(&rabbit_text(), "rabbit.toml").unwrap();
    let five = robot.five_link().unwrap();
    assert_eq!(five.params, Params::RABBIT);
    assert_eq!(five.torque_limits, [75.0, 75.0, 50.0, 50.0]);
    assert_eq!(robot.root().name, "torso");
    assert!((robot.total_mass() - 32.0).abs() < 1e-12);
    let path = robots_dir().join("rabbit.toml");
    assert_eq!(load_params(Some(&path)).unwrap(), Params::RABBIT);
    let params = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/params/rabbit.toml"
    ));
    assert_eq!(load_params(Some(params)).unwrap(), Params::RABBIT);
    assert!(names().contains(&"rabbit".to_string()));
    assert_eq!(find("rabbit"), path);
    assert_eq!(find("my/robot.toml"), Path::new("my/robot.toml"));
}

/// Every way a robot file can be wrong is refused on one line naming the field.
#[test]
fn a_bad_robot_file_is_refused_naming_the_field() {
    let good = rabbit_text();
    let swap = |old: &str, new: &str| {
        assert!(good.contains(old), "{old}");
        good.replacen(old, new, 1)
    };
    let many_links: String = (0..70)
        .map(|i| {
            format!(
                "\n[[link]]\nname = \"l{i}\"\nmass = 1.0\nlength = 1.0\ninertia = 1.0\ncom = 0.5\n"
            )
        })
        .collect();
    let cases: Vec<(String, &str)> = vec![
        (
            swap("mass = 12.0", "mass = -12.0"),
            "`link[0].mass` must be a finite number in [0, 1000]",
        ),
        (swap("mass = 12.0", "mass = nan"), "`link[0].mass`"),
        (swap("inertia = 1.33", "inertia = inf"), "`link[0].inertia`"),
        (swap("length = 0.63", "length = 0.0"), "`link[0].length`"),
        (swap("gravity = 9.81", "gravity = -9.81"), "`gravity`"),
        (
            swap("parent = \"torso\"", "parent = \"pelvis\""),
            "`joint[0].parent` names no link: `pelvis`",
        ),
        (
            swap("child = \"tibia-1\"", "child = \"femur-1\""),
            "`joint[1].child` `femur-1` cannot hang from itself",
        ),
        (swap("child = \"tibia-1\"", "child = \"torso\""), "cycle"),
        (
            swap("child = \"femur-2\"", "child = \"femur-1\""),
            "already hangs from joint `hip-1`",
        ),
        (
            swap("torque_limit = 75.0\n", ""),
            "`joint[0].torque_limit` is required",
        ),
        (
            swap("torque_limit = 75.0", "torque_limit = 1e9"),
            "`joint[0].torque_limit`",
        ),
        (
            swap("friction = 10.0", "friction = -1.0"),
            "`joint[0].friction`",
        ),
        (
            swap("name = \"femur-2\"", "name = \"femur-1\""),
            "`link.name` `femur-1` is used twice",
        ),
        (
            swap("link = \"tibia-1\"", "link = \"shin\""),
            "`contact[0].link` names no link",
        ),
        (
            swap("at = [0.4, 0.0]", "at = [0.4, nan]"),
            "`contact[0].at[1]`",
        ),
        (
            swap("[\"knee-1\", \"knee-2\"]", "[\"knee-1\", \"ankle\"]"),
            "`legs.joints[1]` names no joint: `ankle`",
        ),
        (
            swap("[\"knee-1\", \"knee-2\"]", "[\"knee-1\", \"knee-1\"]"),
            "twice in one",
        ),
        (
            swap(
                "joints = [[\"hip-1\", \"hip-2\"], [\"knee-1\", \"knee-2\"]]",
                "joints = [[\"hip-1\", \"knee-2\"], [\"knee-1\", \"hip-2\"]]",
            ),
            "`legs.joints[0]` `hip-1` and `knee-2` are not alike",
        ),
        (
            swap("contacts = [[\"foot-1\", \"foot-2\"]]", "contacts = []"),
            "the contact `foot-1` is on no leg",
        ),
        (
            good.replace("mass = 3.2", "mass = 3.3")
                .replacen("mass = 3.3", "mass = 3.2", 1),
            "`legs.joints[1]`",
        ),
        (
            format!("{good}{many_links}"),
            "`link` 75 of them: at most 64",
        ),
        (
            swap("gravity = 9.81", "gravity = 9.81\ncolour = \"red\""),
            "unknown field `colour`",
        ),
        (swap("mass = 12.0", "mass = \"heavy\""), "invalid type"),
        (
            good.split("[[contact]]").next().unwrap().to_string(),
            "missing field `contact`",
        ),
    ];
    let more: Vec<(String, &str)> = vec![
        // The review's: legs listed the other way round, a contact on the torso, a leg's
        // joint in no pair, a massless link with no inertia, a joint beyond its link.
        (
            swap("[\"knee-1\", \"knee-2\"]", "[\"knee-2\", \"knee-1\"]"),
            "`legs.joints[1]` `knee-2` is not a joint of leg 1",
        ),
        (
            swap("link = \"tibia-1\"", "link = \"torso\""),
            "`legs.contacts[0]` `foot-1` and `foot-2` must be the same point of the two legs",
        ),
        (
            swap(
                "joints = [[\"hip-1\", \"hip-2\"], [\"knee-1\", \"knee-2\"]]",
                "joints = [[\"knee-1\", \"knee-2\"]]",
            ),
            "`legs.joints` the joint `hip-1` of a leg is in no pair",
        ),
        (
            swap("inertia = 1.33", "inertia = 0.0"),
            "`link[0].inertia` must be a finite number in (0, 1000]",
        ),
        (
            swap(
                "at = 0.4\ntorque_limit = 50.0",
                "at = 9.0\ntorque_limit = 50.0",
            ),
            "`joint[1].at` must be a finite number in [0, 0.4]",
        ),
        (
            swap("com = 0.24", "com = 0.7"),
            "`link[0].com` must be a finite number in [0, 0.63]",
        ),
        (
            swap("at = [0.4, 0.0]", "at = [0.4, 0.5]"),
            "`contact[0].at[1]`",
        ),
        (
            swap("parent = \"torso\"", "parent = \"a\\nb\""),
            "names no link: `a?b`",
        ),
        (swap("mass = 12.0", "mass = 12.0 12"), "bad.toml: line 15: "),
    ];
    for (text, needle) in cases.iter().chain(&more) {
        let e = Robot::from_toml(text, "bad.toml")
            .expect_err(needle)
            .to_string();
        assert!(e.starts_with("bad.toml: "), "{e}");
        assert!(e.contains(needle), "wanted `{needle}` in: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

/// A robot of another shape is a robot, but not one the five-link model runs: said so.
#[test]
fn a_robot_of_another_shape_is_checked_but_not_run_as_rabbit() {
    let feet = rabbit_text()
        .replace(
            "[[contact]]\nname = \"foot-1\"",
            "[[contact]]\nname = \"heel-1\"\nlink = \"tibia-1\"\nat = [0.4, -0.06]\n\n[[contact]]\nname = \"foot-1\"",
        )
        .replace(
            "[[contact]]\nname = \"foot-2\"",
            "[[contact]]\nname = \"heel-2\"\nlink = \"tibia-2\"\nat = [0.4, -0.06]\n\n[[contact]]\nname = \"foot-2\"",
        )
        .replace(
            "contacts = [[\"foot-1\", \"foot-2\"]]",
            "contacts = [[\"foot-1\", \"foot-2\"], [\"heel-1\", \"heel-2\"]]",
        );
    // Other torque limits than the thesis': the controllers would not know them.
    let weak = rabbit_text().replace("torque_limit = 75.0", "torque_limit = 1.0");
    let e = Robot::from_toml(&weak, "weak.toml")
        .unwrap()
        .five_link()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`joint `hip-1`.torque_limit` must be 75 N m"),
        "{e}"
    );
    let robot = Robot::from_toml(&feet, "heels.toml").unwrap();
    let e = robot.five_link().unwrap_err().to_string();
    assert!(
        e.contains("not of RABBIT's shape") && e.contains("tibia-1"),
        "{e}"
    );
    let path = std::env::temp_dir().join(format!("walker-heels-{}.toml", std::process::id()));
    std::fs::write(&path, &feet).unwrap();
    let e = load_params(Some(&path)).unwrap_err().to_string();
    let _ = std::fs::remove_file(&path);
    assert!(e.starts_with(&path.display().to_string()), "{e}");
}
