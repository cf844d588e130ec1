//! Robots as data: a planar robot is a file (`assets/robots/NAME.toml`) of links (mass,
//! length, centre of mass, inertia), revolute joints (which link hangs from which, where,
//! whether a motor drives it and its torque limit, its viscous friction), the points that
//! touch the ground, and the two legs, which swap roles at every impact.
//!
//! [`Robot`] is a robot file checked: a tree of links (one root, each other link hanging
//! from one joint, no cycle, everything reachable), names unique and known, numbers finite
//! and of a walker's scale, legs that mirror each other. An error names the file and the
//! field, on one line.
//!
//! The simulator runs the robots of RABBIT's shape (a torso, two legs of femur and tibia,
//! point feet: [`Robot::five_link`]) on the closed-form five-link model of
//! [`crate::dynamics`]; `assets/robots/rabbit.toml` is thesis Table 2.1 and gives exactly
//! [`Params::RABBIT`].

pub mod file;
#[cfg(test)]
pub(crate) mod testing;
pub mod tree;

pub use file::{ContactSpec, JointSpec, LegsSpec, LinkSpec, RobotFile};

use crate::params::{Friction, Link, Params, ParamsError};
use std::path::{Path, PathBuf};

/// At most this many links, joints or contacts: a walker, not a tree of a thousand bars.
pub const MAX_PARTS: usize = 64;
/// Bounds of reason, as for [`Params`]: so that a typo is an error, not an overflow.
const MAX_MASS: f64 = 1e3;
const MAX_LENGTH: f64 = 10.0;
const MAX_INERTIA: f64 = 1e3;
const MAX_TORQUE: f64 = 1e4;
const MAX_FRICTION: f64 = 1e3;
const MAX_NAME: usize = 64;

/// A robot file that cannot be used: the file and the field, on one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    #[error("{path}: {message}")]
    File { path: String, message: String },
    #[error("{path}: `{field}` {message}")]
    Field {
        path: String,
        field: String,
        message: String,
    },
}

/// A checked robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub file: RobotFile,
    /// Where it was read from (`<toml>` for text).
    pub origin: String,
    /// The link no joint hangs.
    root: usize,
}

/// What a robot of RABBIT's shape is in the five-link model's terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveLink {
    pub params: Params,
    /// N m, on `(q1, q2, q3, q4)`: stance hip, swing hip, stance knee, swing knee.
    pub torque_limits: [f64; 4],
}

/// The folders of the robots `--robot NAME` names, first to last: `assets/robots` of the
/// working directory, then of the source tree (absolute paths, so that a name means the same
/// file from every folder of the checkout).
pub fn robot_dirs() -> Vec<PathBuf> {
    let here = std::path::absolute("assets/robots").unwrap_or_else(|_| "assets/robots".into());
    let source = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(|repo| repo.join("assets/robots"));
    let mut dirs = vec![here];
    dirs.extend(source.filter(|s| s.is_dir() && !dirs.contains(s)));
    dirs
}

/// The folder a robot's name is looked for in first that has it: [`robot_dirs`].
pub fn robots_dir() -> PathBuf {
    let dirs = robot_dirs();
    dirs.iter()
        .find(|d| d.is_dir())
        .cloned()
        .unwrap_or_else(|| dirs[0].clone())
}

/// The file `--robot` names: a path (it has a `/` or ends in `.toml`, or a file of that name
/// is here), or the name of a robot of [`robot_dirs`] (the first that has it).
pub fn find(name_or_path: &str) -> PathBuf {
    if !is_name(name_or_path) || Path::new(name_or_path).is_file() {
        return PathBuf::from(name_or_path);
    }
    let file = format!("{name_or_path}.toml");
    let dirs = robot_dirs();
    dirs.iter()
        .map(|d| d.join(&file))
        .find(|p| p.is_file())
        .unwrap_or_else(|| dirs[0].join(&file))
}

/// Whether `--robot`'s value is a name (no `/`, not ending in `.toml`) rather than a path.
pub fn is_name(name_or_path: &str) -> bool {
    !(name_or_path.contains('/') || name_or_path.ends_with(".toml"))
}

/// The file of `--robot NAME|FILE`: a path as is; a name must be a robot of
/// [`robot_dirs`] (the error lists them).
pub fn resolve(name_or_path: &str) -> Result<PathBuf, String> {
    let path = find(name_or_path);
    if is_name(name_or_path) && !path.is_file() {
        return Err(format!(
            "unknown robot `{}` (robots: {}; or give a robot file's path)",
            shown(name_or_path),
            names().join(", ")
        ));
    }
    Ok(path)
}

/// The names of the robots of [`robot_dirs`].
pub fn names() -> Vec<String> {
    let mut names: Vec<String> = robot_dirs()
        .iter()
        .flat_map(|d| crate::text::files_in(d, "toml"))
        .filter_map(|p| Some(p.file_stem()?.to_str()?.to_string()))
        .collect();
    names.sort();
    names.dedup();
    names
}

/// A name from a file as an error shows it: at most 40 characters, no line breaks.
fn shown(name: &str) -> String {
    name.chars()
        .take(40)
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

/// The five-link parameters of a parameter file (`assets/params/*.toml`), of a robot file
/// of RABBIT's shape, or of a robot named (`rabbit`: [`resolve`]); RABBIT when there is none.
pub fn load_params(path: Option<&Path>) -> Result<Params, RobotError> {
    let Some(path) = path else {
        return Ok(Params::RABBIT);
    };
    // A robot's name (`rabbit`), unless a file of that name is here: as `--robot` takes it.
    let named;
    let path = match path.to_str() {
        Some(n) if is_name(n) => {
            named = resolve(n).map_err(|message| RobotError::File {
                path: shown(n),
                message,
            })?;
            named.as_path()
        }
        _ => path,
    };
    let shown = path.display().to_string();
    let text = crate::text::read_text(path).map_err(|m| RobotError::File {
        path: shown.clone(),
        message: format!("cannot read this robot or parameter file: {m}"),
    })?;
    // A robot file has links; a parameter file has a torso.
    let is_robot = text.lines().any(|l| l.trim_start().starts_with("[[link]]"));
    if is_robot {
        return Ok(Robot::from_toml(&text, &shown)?.five_link()?.params);
    }
    Params::from_toml(&text).map_err(|e| RobotError::File {
        path: shown,
        message: match e {
            ParamsError::File { message, .. } => {
                format!("not a parameter file (nor a robot file: no [[link]]): {message}")
            }
            other => other.to_string(),
        },
    })
}

impl Robot {
    /// Reads and checks a robot file.
    pub fn load(path: &Path) -> Result<Robot, RobotError> {
        let shown = path.display().to_string();
        let text = crate::text::read_text(path).map_err(|m| RobotError::File {
            path: shown.clone(),
            message: format!("cannot read this robot file: {m}"),
        })?;
        Robot::from_toml(&text, &shown)
    }

    /// Parses and checks a robot's TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Robot, RobotError> {
        // Counted before parsing: a 16 MiB file of links is refused, not built.
        for what in ["link", "joint", "contact"] {
            let header = format!("[[{what}]]");
            let n = text
                .lines()
                .filter(|l| l.trim_start().starts_with(&header))
                .count();
            if n > MAX_PARTS {
                return Err(RobotError::Field {
                    path: origin.into(),
                    field: what.into(),
                    message: format!("{n} of them: at most {MAX_PARTS}"),
                });
            }
        }
        let file: RobotFile = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            RobotError::File {
                path: origin.into(),
                message: format!(
                    "{}{}",
                    line.map_or(String::new(), |l| format!("line {l}: ")),
                    e.message().replace('\n', " ")
                ),
            }
        })?;
        Robot::new(file, origin)
    }

    /// Checks a robot.
    pub fn new(file: RobotFile, origin: &str) -> Result<Robot, RobotError> {
        let root = check(&file).map_err(|(field, message)| RobotError::Field {
            path: origin.into(),
            field,
            message,
        })?;
        Ok(Robot {
            file,
            origin: origin.into(),
            root,
        })
    }

    /// The link no joint hangs (the torso of a biped).
    pub fn root(&self) -> &LinkSpec {
        &self.file.links[self.root]
    }

    pub fn link(&self, name: &str) -> Option<&LinkSpec> {
        self.file.links.iter().find(|l| l.name == name)
    }

    /// The joints that hang from `link`.
    pub fn children<'a>(&'a self, link: &'a str) -> impl Iterator<Item = &'a JointSpec> + 'a {
        self.file.joints.iter().filter(move |j| j.parent == link)
    }

    pub fn total_mass(&self) -> f64 {
        self.file.links.iter().map(|l| l.mass).sum()
    }

    /// The robot as the five-link walker (thesis ch. 2), if it has RABBIT's shape: a root
    /// link (the torso) with two hips at its proximal end, each a femur with a knee at its
    /// far end, each knee a tibia with a point foot at its far end and nothing below, every
    /// joint actuated, the legs' pairs the hips, the knees and the feet.
    pub fn five_link(&self) -> Result<FiveLink, RobotError> {
        let not = |why: String| RobotError::Field {
            path: self.origin.clone(),
            field: "link".into(),
            message: format!(
                "this robot is not of RABBIT's shape (a torso, two legs of femur and tibia, \
                 point feet), the only one the simulator builds yet: {why}"
            ),
        };
        let f = &self.file;
        if f.links.len() != 5 {
            return Err(not(format!("it has {} links, not 5", f.links.len())));
        }
        let torso = self.root();
        let hips: Vec<&JointSpec> = self.children(&torso.name).collect();
        if hips.len() != 2 || hips.iter().any(|h| h.at != 0.0) {
            return Err(not(format!(
                "the root `{}` must carry two hips at its proximal end (at = 0)",
                torso.name
            )));
        }
        let mut legs = Vec::new();
        for hip in &hips {
            let femur = self.link(&hip.child).expect("checked");
            let knees: Vec<&JointSpec> = self.children(&femur.name).collect();
            let [knee] = knees.as_slice() else {
                return Err(not(format!(
                    "the femur `{}` must carry one knee",
                    femur.name
                )));
            };
            if knee.at != femur.length {
                return Err(not(format!(
                    "the knee `{}` must be at the femur's far end (at = {})",
                    knee.name, femur.length
                )));
            }
            let tibia = self.link(&knee.child).expect("checked");
            if self.children(&tibia.name).next().is_some() {
                return Err(not(format!("the tibia `{}` carries a joint", tibia.name)));
            }
            let feet: Vec<&ContactSpec> =
                f.contacts.iter().filter(|c| c.link == tibia.name).collect();
            let [foot] = feet.as_slice() else {
                return Err(not(format!(
                    "the tibia `{}` must have one contact",
                    tibia.name
                )));
            };
            if foot.at != [tibia.length, 0.0] {
                return Err(not(format!(
                    "the foot `{}` must be at the tibia's far end (at = [{}, 0.0])",
                    foot.name, tibia.length
                )));
            }
            legs.push((*hip, femur, *knee, tibia));
        }
        if f.contacts.len() != 2 {
            return Err(not(format!(
                "it has {} contacts, not 2 feet",
                f.contacts.len()
            )));
        }
        // The legs pair the hips and the knees (check_legs: the feet too, and then the
        // second leg is the first's twin, so the model's one femur and tibia are both legs').
        if f.legs.joints.len() != 2 || f.joints.len() != 4 {
            return Err(not(
                "its `legs` must pair the two hips and the two knees".into()
            ));
        }
        let (hip, femur, knee, tibia) = legs[0];
        for j in [hip, knee] {
            if !j.actuated {
                return Err(not(format!("the joint `{}` has no motor", j.name)));
            }
        }
        // The controllers saturate at the thesis' limits: a robot with others would be run
        // at limits it does not have.
        for (j, t) in [(hip, 75.0), (knee, 50.0)] {
            if j.torque_limit != Some(t) {
                return Err(RobotError::Field {
                    path: self.origin.clone(),
                    field: format!("joint `{}`.torque_limit", j.name),
                    message: format!(
                        "must be {t} N m: the controllers saturate at the thesis' limits (hips \
                         75, knees 50 N m), so other limits are not built yet"
                    ),
                });
            }
        }
        let bar = |l: &LinkSpec| Link {
            mass: l.mass,
            length: l.length,
            inertia: l.inertia,
            com: l.com,
        };
        let params = Params {
            torso: bar(torso),
            femur: bar(femur),
            tibia: bar(tibia),
            friction: Friction {
                hip: hip.friction,
                knee: knee.friction,
            },
            gravity: f.gravity,
        };
        params.validate().map_err(|e| RobotError::Field {
            path: self.origin.clone(),
            field: "link".into(),
            message: format!("as the five-link walker: {e}"),
        })?;
        let limit = |j: &JointSpec| j.torque_limit.expect("checked: actuated joints have one");
        Ok(FiveLink {
            params,
            torque_limits: [limit(hip), limit(hip), limit(knee), limit(knee)],
        })
    }
}

/// Checks a robot file; the root link's index, or the field at fault and why.
fn check(f: &RobotFile) -> Result<usize, (String, String)> {
    let err = |field: String, message: String| Err((field, message));
    let number = |field: String, v: f64, lo: f64, hi: f64, open_lo: bool| {
        let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
        if ok {
            Ok(())
        } else {
            let lo_bracket = if open_lo { "(" } else { "[" };
            Err((
                field,
                format!("must be a finite number in {lo_bracket}{lo}, {hi}] (got {v})"),
            ))
        }
    };
    let name = |field: String, n: &str| {
        if n.is_empty() || n.len() > MAX_NAME || n.chars().any(|c| c.is_control()) {
            Err((
                field,
                format!("must be a name of 1 to {MAX_NAME} printable characters"),
            ))
        } else {
            Ok(())
        }
    };
    name("name".into(), &f.name)?;
    number("gravity".into(), f.gravity, 0.0, 100.0, true)?;
    for (what, n) in [
        ("link", f.links.len()),
        ("joint", f.joints.len()),
        ("contact", f.contacts.len()),
    ] {
        if n > MAX_PARTS {
            return err(what.into(), format!("{n} of them: at most {MAX_PARTS}"));
        }
    }
    if f.links.is_empty() {
        return err("link".into(), "a robot needs at least one link".into());
    }
    if f.contacts.is_empty() {
        return err(
            "contact".into(),
            "a robot needs at least one point that touches the ground".into(),
        );
    }
    let unique = |what: &str, names: Vec<&str>| -> Result<(), (String, String)> {
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err((format!("{what}.name"), format!("`{n}` is used twice")));
            }
        }
        Ok(())
    };
    for (i, l) in f.links.iter().enumerate() {
        let at = |k: &str| format!("link[{i}].{k}");
        name(at("name"), &l.name)?;
        number(at("mass"), l.mass, 0.0, MAX_MASS, false)?;
        number(at("length"), l.length, 0.0, MAX_LENGTH, true)?;
        // Every link turning with some inertia keeps D positive definite (D = Aᵀ D_θ A with
        // D_θ ≥ diag(I), A invertible); a link may still be massless.
        number(at("inertia"), l.inertia, 0.0, MAX_INERTIA, true)?;
        number(at("com"), l.com, 0.0, l.length, false)?;
    }
    unique("link", f.links.iter().map(|l| l.name.as_str()).collect())?;
    let total: f64 = f.links.iter().map(|l| l.mass).sum();
    if total <= 0.0 {
        return err("link".into(), "the links weigh nothing in all".into());
    }
    let index = |n: &str| f.links.iter().position(|l| l.name == n);
    let mut parent = vec![None; f.links.len()];
    for (i, j) in f.joints.iter().enumerate() {
        let at = |k: &str| format!("joint[{i}].{k}");
        name(at("name"), &j.name)?;
        let Some(p) = index(&j.parent) else {
            return err(
                at("parent"),
                format!("names no link: `{}`", shown(&j.parent)),
            );
        };
        let Some(c) = index(&j.child) else {
            return err(at("child"), format!("names no link: `{}`", shown(&j.child)));
        };
        if p == c {
            return err(
                at("child"),
                format!("`{}` cannot hang from itself", j.child),
            );
        }
        if let Some(other) = parent[c] {
            return err(
                at("child"),
                format!(
                    "`{}` already hangs from joint `{}`: a link hangs from one joint",
                    j.child, f.joints[other as usize].name
                ),
            );
        }
        parent[c] = Some(i as u32);
        number(at("at"), j.at, 0.0, f.links[p].length, false)?;
        number(at("friction"), j.friction, 0.0, MAX_FRICTION, false)?;
        match (j.actuated, j.torque_limit) {
            (true, None) => {
                return err(
                    at("torque_limit"),
                    "is required for an actuated joint".into(),
                );
            }
            (_, Some(t)) => number(at("torque_limit"), t, 0.0, MAX_TORQUE, true)?,
            (false, None) => {}
        }
    }
    unique("joint", f.joints.iter().map(|j| j.name.as_str()).collect())?;
    let roots: Vec<usize> = (0..f.links.len())
        .filter(|&i| parent[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return err(
                "joint".into(),
                "every link hangs from a joint: the joints make a cycle".into(),
            );
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&i| f.links[i].name.as_str()).collect();
            return err(
                "joint".into(),
                format!(
                    "the links {} hang from nothing: the robot is not one tree",
                    names.join(", ")
                ),
            );
        }
    };
    // Every link reaches the root through its parents (no cycle away from the root).
    for start in 0..f.links.len() {
        let (mut at, mut hops) = (start, 0);
        while let Some(j) = parent[at] {
            at = index(&f.joints[j as usize].parent).expect("checked");
            hops += 1;
            if hops > f.links.len() {
                return err(
                    "joint".into(),
                    format!(
                        "the link `{}` hangs in a cycle of joints",
                        f.links[start].name
                    ),
                );
            }
        }
    }
    for (i, c) in f.contacts.iter().enumerate() {
        let at = |k: &str| format!("contact[{i}].{k}");
        name(at("name"), &c.name)?;
        let Some(l) = index(&c.link) else {
            return err(at("link"), format!("names no link: `{}`", shown(&c.link)));
        };
        let reach = f.links[l].length;
        for (k, v) in c.at.iter().enumerate() {
            number(format!("contact[{i}].at[{k}]"), *v, -reach, reach, false)?;
        }
    }
    unique(
        "contact",
        f.contacts.iter().map(|c| c.name.as_str()).collect(),
    )?;
    check_legs(f, &parent)?;
    Ok(root)
}

/// The two of a legs' pair, found by `find`: both named, and neither in an earlier pair
/// (`seen` holds the names paired so far).
fn pair<'a, T>(
    field: &str,
    [a, b]: [&'a String; 2],
    what: &str,
    seen: &mut Vec<&'a str>,
    find: impl Fn(&str) -> Option<&'a T>,
) -> Result<(&'a T, &'a T), (String, String)> {
    let (Some(ta), Some(tb)) = (find(a), find(b)) else {
        let missing = if find(a).is_none() { a } else { b };
        return Err((
            field.into(),
            format!("names no {what}: `{}`", shown(missing)),
        ));
    };
    for n in [a, b] {
        if seen.contains(&n.as_str()) {
            return Err((
                field.into(),
                format!("`{n}` is in two pairs, or twice in one"),
            ));
        }
        seen.push(n);
    }
    Ok((ta, tb))
}

/// The legs' pairs: known names, each in one pair, the two of a pair alike (the same place,
/// motor, friction, and the same link below) and each on its own leg, leg 1 first, so that
/// swapping the legs at an impact changes nothing but which one stands. A leg is the links on
/// the way from the root to its contacts (leg 1: the first of each contact pair); every
/// contact is on a leg.
fn check_legs(f: &RobotFile, parent: &[Option<u32>]) -> Result<(), (String, String)> {
    let index = |n: &str| f.links.iter().position(|l| l.name == n);
    let leg = |side: usize| {
        let mut links = vec![false; f.links.len()];
        for pair in &f.legs.contacts {
            let Some(c) = f.contacts.iter().find(|c| c.name == pair[side]) else {
                continue;
            };
            let mut at = index(&c.link);
            while let Some(l) = at {
                links[l] = true;
                at = parent[l].and_then(|j| index(&f.joints[j as usize].parent));
            }
        }
        links
    };
    let (one, two) = (leg(0), leg(1));
    // A link of leg `side` alone.
    let own = |l: usize, side: usize| {
        if side == 0 {
            one[l] && !two[l]
        } else {
            two[l] && !one[l]
        }
    };
    let mut seen: Vec<&str> = Vec::new();
    for (i, [a, b]) in f.legs.contacts.iter().enumerate() {
        let field = format!("legs.contacts[{i}]");
        let (ca, cb) = pair(&field, [a, b], "contact", &mut seen, |n| {
            f.contacts.iter().find(|c| c.name == n)
        })?;
        let on_leg = |c: &ContactSpec, side| own(index(&c.link).expect("checked"), side);
        if ca.at != cb.at || !on_leg(ca, 0) || !on_leg(cb, 1) {
            return Err((
                field,
                format!(
                    "`{a}` and `{b}` must be the same point of the two legs, each on a link \
                     of its own leg"
                ),
            ));
        }
    }
    if let Some(c) = f.contacts.iter().find(|c| !seen.contains(&c.name.as_str())) {
        return Err((
            "legs.contacts".into(),
            format!("the contact `{}` is on no leg", c.name),
        ));
    }
    let mut seen: Vec<&str> = Vec::new();
    for (i, [a, b]) in f.legs.joints.iter().enumerate() {
        let field = format!("legs.joints[{i}]");
        let (ja, jb) = pair(&field, [a, b], "joint", &mut seen, |n| {
            f.joints.iter().find(|j| j.name == n)
        })?;
        let link = |n: &str| f.links.iter().find(|l| l.name == n).expect("checked");
        let (la, lb) = (link(&ja.child), link(&jb.child));
        let same_link =
            (la.mass, la.length, la.inertia, la.com) == (lb.mass, lb.length, lb.inertia, lb.com);
        let same_joint = (ja.at, ja.actuated, ja.torque_limit, ja.friction)
            == (jb.at, jb.actuated, jb.torque_limit, jb.friction);
        if !(same_link && same_joint) {
            return Err((
                field,
                format!(
                    "`{a}` and `{b}` are not alike (joint place, motor, friction, and the link below)"
                ),
            ));
        }
        for (side, j) in [ja, jb].into_iter().enumerate() {
            if !own(index(&j.child).expect("checked"), side) {
                return Err((
                    field,
                    format!(
                        "`{}` is not a joint of leg {}: list each pair leg 1 first (the leg \
                         of the first contact of each contact pair)",
                        j.name,
                        side + 1
                    ),
                ));
            }
        }
    }
    // Every joint of a leg is in a pair: the legs are twins.
    if let Some(j) = f.joints.iter().find(|j| {
        let c = index(&j.child).expect("checked");
        (one[c] != two[c]) && !seen.contains(&j.name.as_str())
    }) {
        return Err((
            "legs.joints".into(),
            format!("the joint `{}` of a leg is in no pair", j.name),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
