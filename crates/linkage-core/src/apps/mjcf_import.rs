//! Import a closed-loop MuJoCo model (MJCF) as a design file (docs/import.md).
//!
//! The two named hinges are the two-axis joint. Every point is given in the frame of the shank, the body the
//! first hinge's body hangs from, at the model's zero configuration (every joint's `qpos = 0`), in the model's
//! own units; each `equality/connect` that closes a loop on the foot is a chain: a crank where the loop's
//! actuated joint is a servo hinge, a linear actuator where it is a slide. The reader resolves what
//! MuJoCo's compiler resolves for these quantities: `<include>`, `<default>` classes and `childclass`,
//! `<compiler angle eulerseq autolimits>`, every orientation form, `<frame>`, joint `ref` and ranges and
//! actuator control ranges.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{short_number as short, LinkageError, Result};
use crate::files::design_file::{
    self, ChainFile, ChainLimitsFile, DesignFile, JointFile, LimitValue, LimitsFile, WorkspaceFile,
};

/// A model element, with the attributes and children it was written with and where it was written.
#[derive(Debug, Clone)]
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<El>,
    /// `file:line`.
    at: String,
}

impl El {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// `<joint name="pitch"> (model.xml:12)`, for messages.
    fn describe(&self) -> String {
        match self.attr("name") {
            Some(n) => format!("<{} name=\"{n}\"> ({})", self.tag, self.at),
            None => format!("<{}> ({})", self.tag, self.at),
        }
    }
}

/// The error of an import, naming the model.
fn error(source_name: &str, message: impl Into<String>) -> LinkageError {
    LinkageError::Mjcf { source_name: source_name.to_string(), message: message.into() }
}

/// Reads files and expands `<include>`: the included file's top element is replaced by its children.
struct Reader {
    /// Include paths are relative to this folder (MuJoCo's rule: the main model's folder).
    base: PathBuf,
    source_name: String,
    /// Files being expanded, to refuse an include cycle.
    stack: Vec<PathBuf>,
}

impl Reader {
    fn parse(&mut self, text: &str, file_label: &str) -> Result<El> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| error(&self.source_name, format!("malformed XML in {file_label}: {e}")))?;
        self.convert(&doc, doc.root_element(), file_label)
    }

    fn convert(&mut self, doc: &roxmltree::Document, node: roxmltree::Node, file_label: &str) -> Result<El> {
        let pos = doc.text_pos_at(node.range().start);
        let mut el = El {
            tag: node.tag_name().name().to_string(),
            attrs: node.attributes().map(|a| (a.name().to_string(), a.value().to_string())).collect(),
            children: Vec::new(),
            at: format!("{file_label}:{}", pos.row),
        };
        for child in node.children().filter(|c| c.is_element()) {
            if child.tag_name().name() == "include" {
                let inc = self.convert(doc, child, file_label)?;
                el.children.extend(self.include(&inc)?.children);
            } else {
                el.children.push(self.convert(doc, child, file_label)?);
            }
        }
        Ok(el)
    }

    fn include(&mut self, inc: &El) -> Result<El> {
        let Some(file) = inc.attr("file") else {
            return Err(error(&self.source_name, format!("{}: has no file attribute", inc.describe())));
        };
        let path = self.base.join(file);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            error(&self.source_name, format!("{}: cannot read {}: {e}", inc.describe(), path.display()))
        })?;
        let canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
        if self.stack.contains(&canonical) || self.stack.len() > 32 {
            return Err(error(&self.source_name, format!("{}: includes itself ({})", inc.describe(), path.display())));
        }
        self.stack.push(canonical);
        let el = self.parse(&text, file);
        self.stack.pop();
        el
    }
}

/// Per element kind (`joint`, `actuator`, ...), the attributes a class sets.
type ClassAttrs = HashMap<String, Vec<(String, String)>>;

/// `<default>` classes: per class its parent and the attributes it sets.
struct Defaults {
    classes: HashMap<String, (Option<String>, ClassAttrs)>,
}

/// Every actuator shortcut shares one default (as in MuJoCo).
const ACTUATORS: [&str; 9] =
    ["general", "motor", "position", "velocity", "intvelocity", "damper", "cylinder", "muscle", "adhesion"];

fn default_kind(tag: &str) -> &str {
    if ACTUATORS.contains(&tag) {
        "actuator"
    } else {
        tag
    }
}

impl Defaults {
    fn new(root: &El, source_name: &str) -> Result<Self> {
        let mut d = Defaults { classes: HashMap::new() };
        d.classes.insert("main".into(), (None, HashMap::new()));
        for el in root.children.iter().filter(|c| c.tag == "default") {
            let class = el.attr("class").unwrap_or("main").to_string();
            d.add(el, class, None, source_name)?;
        }
        Ok(d)
    }

    fn add(&mut self, el: &El, class: String, parent: Option<String>, source_name: &str) -> Result<()> {
        let mut own: ClassAttrs = self.classes.get(&class).map(|c| c.1.clone()).unwrap_or_default();
        for c in &el.children {
            if c.tag == "default" {
                let Some(name) = c.attr("class") else {
                    return Err(error(source_name, format!("{}: a nested default needs a class", c.describe())));
                };
                self.add(c, name.to_string(), Some(class.clone()), source_name)?;
            } else {
                let kind = own.entry(default_kind(&c.tag).to_string()).or_default();
                for (k, v) in &c.attrs {
                    kind.retain(|(k0, _)| k0 != k);
                    kind.push((k.clone(), v.clone()));
                }
            }
        }
        let parent = parent.or_else(|| self.classes.get(&class).and_then(|c| c.0.clone()));
        self.classes.insert(class, (parent, own));
        Ok(())
    }

    /// The attribute `key` of an element of kind `tag` in `class`, from the class or its ancestors.
    fn lookup(&self, class: &str, tag: &str, key: &str) -> Option<&str> {
        let mut c = Some(class);
        let mut depth = 0;
        while let Some(name) = c {
            let (parent, kinds) = self.classes.get(name)?;
            if let Some(v) = kinds.get(default_kind(tag)).and_then(|a| a.iter().find(|(k, _)| k == key)) {
                return Some(v.1.as_str());
            }
            c = parent.as_deref();
            depth += 1;
            if depth > 64 {
                return None;
            }
        }
        None
    }
}

/// `<compiler>`'s settings that change the numbers read.
#[derive(Clone, Copy)]
struct Compiler {
    /// Radians per unit of the file's angles.
    angle: f64,
    eulerseq: [u8; 3],
    autolimits: bool,
}

/// An element with its defaults class resolved: attributes read through it come from the element, else
/// its class.
struct Attrs<'a> {
    el: &'a El,
    class: String,
    defaults: &'a Defaults,
    source_name: &'a str,
}

impl<'a> Attrs<'a> {
    fn new(el: &'a El, childclass: &str, defaults: &'a Defaults, source_name: &'a str) -> Result<Self> {
        let class = el.attr("class").unwrap_or(childclass).to_string();
        if !defaults.classes.contains_key(&class) {
            return Err(error(source_name, format!("{}: class \"{class}\" is not defined", el.describe())));
        }
        Ok(Self { el, class, defaults, source_name })
    }

    fn get(&self, key: &str) -> Option<&'a str> {
        self.el.attr(key).or_else(|| self.defaults.lookup(&self.class, &self.el.tag, key))
    }

    fn err(&self, message: impl std::fmt::Display) -> LinkageError {
        error(self.source_name, format!("{}: {message}", self.el.describe()))
    }

    /// `key` as exactly `n` finite numbers, if given.
    fn reals(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>> {
        let Some(text) = self.get(key) else { return Ok(None) };
        let v: Vec<f64> = text
            .split_whitespace()
            .map(str::parse::<f64>)
            .collect::<Result<_, _>>()
            .map_err(|_| self.err(format!("{key}=\"{text}\" must be {n} numbers")))?;
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(self.err(format!("{key}=\"{text}\" must be {n} finite numbers")));
        }
        Ok(Some(v))
    }

    fn vector(&self, key: &str) -> Result<Option<Vector3<f64>>> {
        Ok(self.reals(key, 3)?.map(|v| Vector3::new(v[0], v[1], v[2])))
    }

    /// `true`, `false` or `auto` (the default).
    fn tristate(&self, key: &str) -> Result<Option<bool>> {
        match self.get(key) {
            None | Some("auto") => Ok(None),
            Some("true") => Ok(Some(true)),
            Some("false") => Ok(Some(false)),
            Some(v) => Err(self.err(format!("{key}=\"{v}\" must be true, false or auto"))),
        }
    }

    /// The `range`-like pair `key`, limited by `limited_key` (auto: limited when given, with autolimits),
    /// scaled by `scale`.
    fn limited_range(&self, key: &str, limited_key: &str, autolimits: bool, scale: f64) -> Result<Option<[f64; 2]>> {
        let range = self.reals(key, 2)?;
        let limited = match self.tristate(limited_key)? {
            Some(l) => l,
            None => autolimits && range.is_some(),
        };
        match (limited, range) {
            (false, _) => Ok(None),
            (true, None) => Err(self.err(format!("{limited_key}=\"true\" but no {key} is given"))),
            (true, Some(r)) if r[0] > r[1] => {
                Err(self.err(format!("{key}=\"{} {}\" must be [lower, upper] with lower <= upper", r[0], r[1])))
            }
            (true, Some(r)) => Ok(Some([r[0] * scale, r[1] * scale])),
        }
    }

    /// The local frame: `pos` and the one orientation given (`quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`).
    fn frame(&self, c: &Compiler) -> Result<Isometry3<f64>> {
        let pos = self.vector("pos")?.unwrap_or_else(Vector3::zeros);
        let given: Vec<&str> = ["quat", "axisangle", "euler", "xyaxes", "zaxis"]
            .into_iter()
            .filter(|k| self.el.attr(k).is_some())
            .collect();
        if given.len() > 1 {
            return Err(self.err(format!("gives more than one orientation ({})", given.join(", "))));
        }
        let unit = |key: &str, v: Vector3<f64>| {
            let n = v.norm();
            if n > 1e-300 && n.is_finite() {
                Ok(v / n)
            } else {
                Err(self.err(format!("{key} has a zero direction")))
            }
        };
        let rot = if let Some(q) = self.reals("quat", 4)? {
            let q = Quaternion::new(q[0], q[1], q[2], q[3]);
            if !(q.norm() > 1e-300) {
                return Err(self.err("quat is zero"));
            }
            UnitQuaternion::from_quaternion(q)
        } else if let Some(a) = self.reals("axisangle", 4)? {
            let axis = unit("axisangle", Vector3::new(a[0], a[1], a[2]))?;
            UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), a[3] * c.angle)
        } else if let Some(e) = self.reals("euler", 3)? {
            let mut q = UnitQuaternion::identity();
            for (i, &ax) in c.eulerseq.iter().enumerate() {
                let axis = match ax.to_ascii_lowercase() {
                    b'x' => Vector3::x_axis(),
                    b'y' => Vector3::y_axis(),
                    _ => Vector3::z_axis(),
                };
                let r = UnitQuaternion::from_axis_angle(&axis, e[i] * c.angle);
                // Lower case: about the rotating frame's axis; upper case: the parent's.
                q = if ax.is_ascii_lowercase() { q * r } else { r * q };
            }
            q
        } else if let Some(v) = self.reals("xyaxes", 6)? {
            let x = unit("xyaxes", Vector3::new(v[0], v[1], v[2]))?;
            let y = Vector3::new(v[3], v[4], v[5]);
            let y = unit("xyaxes", y - x * x.dot(&y))?;
            let m = Matrix3::from_columns(&[x, y, x.cross(&y)]);
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
        } else if let Some(z) = self.vector("zaxis")? {
            let z = unit("zaxis", z)?;
            UnitQuaternion::rotation_between(&Vector3::z(), &z)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
        } else {
            UnitQuaternion::identity()
        };
        Ok(Isometry3::from_parts(Translation3::from(pos), rot))
    }
}

/// A joint's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Hinge,
    Slide,
    Ball,
    Free,
}

impl Kind {
    fn word(self) -> &'static str {
        match self {
            Kind::Hinge => "hinge",
            Kind::Slide => "slide",
            Kind::Ball => "ball",
            Kind::Free => "free",
        }
    }
}

#[derive(Debug, Clone)]
struct Body {
    name: Option<String>,
    parent: usize,
    /// Pose in its parent body's frame at `qpos0` (the model as written), `<frame>`s included.
    local: Isometry3<f64>,
    joints: Vec<usize>,
    desc: String,
}

#[derive(Debug, Clone)]
struct Joint {
    name: Option<String>,
    kind: Kind,
    body: usize,
    /// In its body's frame; after [`Model::in_shank`], in the shank's, at `qpos0`.
    anchor: Vector3<f64>,
    /// Unit axis (hinge, slide), in the same frame as `anchor`.
    axis: Vector3<f64>,
    /// Radians (hinge, ball) or length (slide); `None` unlimited.
    range: Option<[f64; 2]>,
    /// `qpos0` (its `ref`): a hinge's in radians, a slide's in the model's length unit; 0 for the others.
    reference: f64,
    desc: String,
}

#[derive(Debug, Clone)]
struct Site {
    body: usize,
    /// In its body's frame.
    pos: Vector3<f64>,
}

/// One side of a connect: the body it joins and its point, given in the frame of body `frame` (the site's
/// body, or `body1` for the anchor form, whose point body2 takes where it is at `qpos0`).
#[derive(Debug, Clone, Copy)]
struct Side {
    body: usize,
    frame: usize,
    point: Vector3<f64>,
}

#[derive(Debug, Clone)]
struct Connect {
    sides: [Side; 2],
    sites: bool,
    desc: String,
}

#[derive(Debug, Clone)]
struct Actuator {
    joint: String,
    /// Its control is a position target (`position`, or `general` with an affine bias).
    position: bool,
    ctrlrange: Option<[f64; 2]>,
    gear: f64,
    desc: String,
}

/// A model's tree at `qpos0`, as far as the import reads it.
struct Model {
    source_name: String,
    name: Option<String>,
    /// `<compiler angle="radian">`: the model's angles are radians.
    radians: bool,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    connects: Vec<Connect>,
    actuators: Vec<Actuator>,
}

struct Builder<'a> {
    compiler: Compiler,
    defaults: &'a Defaults,
    source_name: &'a str,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    sites: HashMap<String, Site>,
}

impl Builder<'_> {
    /// The children of a body (or frame) element `el` of body `body`, at pose `pose` in that body's frame.
    fn walk(&mut self, el: &El, body: usize, pose: Isometry3<f64>, childclass: &str) -> Result<()> {
        for c in &el.children {
            match c.tag.as_str() {
                "body" | "frame" => {
                    let a = Attrs::new(c, childclass, self.defaults, self.source_name)?;
                    let child_pose = pose * a.frame(&self.compiler)?;
                    let cc = c.attr("childclass").unwrap_or(childclass);
                    if c.attr("childclass").is_some() && !self.defaults.classes.contains_key(cc) {
                        return Err(a.err(format!("childclass \"{cc}\" is not defined")));
                    }
                    if c.tag == "frame" {
                        self.walk(c, body, child_pose, cc)?;
                    } else {
                        self.bodies.push(Body {
                            name: c.attr("name").map(str::to_string),
                            parent: body,
                            local: child_pose,
                            joints: Vec::new(),
                            desc: c.describe(),
                        });
                        let id = self.bodies.len() - 1;
                        self.walk(c, id, Isometry3::identity(), cc)?;
                    }
                }
                "joint" | "freejoint" => {
                    let a = Attrs::new(c, childclass, self.defaults, self.source_name)?;
                    if body == 0 || el.tag == "frame" {
                        return Err(a.err("a joint must be inside a body (not the worldbody or a frame)"));
                    }
                    let kind = if c.tag == "freejoint" {
                        Kind::Free
                    } else {
                        match a.get("type").unwrap_or("hinge") {
                            "hinge" => Kind::Hinge,
                            "slide" => Kind::Slide,
                            "ball" => Kind::Ball,
                            "free" => Kind::Free,
                            t => return Err(a.err(format!("type=\"{t}\" is not a joint type"))),
                        }
                    };
                    let axis = a.vector("axis")?.unwrap_or_else(Vector3::z);
                    let n = axis.norm();
                    if (kind == Kind::Hinge || kind == Kind::Slide) && !(n > 1e-300) {
                        return Err(a.err("axis is zero"));
                    }
                    let scale = if kind == Kind::Slide { 1.0 } else { self.compiler.angle };
                    let range = match kind {
                        Kind::Free => None,
                        _ => a.limited_range("range", "limited", self.compiler.autolimits, scale)?,
                    };
                    let reference = match kind {
                        Kind::Hinge => a.reals("ref", 1)?.map_or(0.0, |r| r[0] * self.compiler.angle),
                        Kind::Slide => a.reals("ref", 1)?.map_or(0.0, |r| r[0]),
                        _ => 0.0,
                    };
                    let pos = a.vector("pos")?.unwrap_or_else(Vector3::zeros);
                    self.joints.push(Joint {
                        name: c.attr("name").map(str::to_string),
                        kind,
                        body,
                        anchor: (pose * nalgebra::Point3::from(pos)).coords,
                        axis: if n > 0.0 { pose.rotation * (axis / n) } else { axis },
                        range,
                        reference,
                        desc: c.describe(),
                    });
                    let id = self.joints.len() - 1;
                    self.bodies[body].joints.push(id);
                }
                "site" => {
                    let a = Attrs::new(c, childclass, self.defaults, self.source_name)?;
                    let local = match (a.el.attr("pos"), a.reals("fromto", 6)?) {
                        (None, Some(f)) => Vector3::new(f[0] + f[3], f[1] + f[4], f[2] + f[5]) / 2.0,
                        _ => a.vector("pos")?.unwrap_or_else(Vector3::zeros),
                    };
                    if let Some(name) = c.attr("name") {
                        let pos = (pose * nalgebra::Point3::from(local)).coords;
                        self.sites.insert(name.to_string(), Site { body, pos });
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

impl Model {
    /// Read a model from its text; includes are read relative to `base`.
    fn read(text: &str, base: &Path, source_name: &str, file_label: &str) -> Result<Self> {
        let mut reader = Reader { base: base.to_path_buf(), source_name: source_name.to_string(), stack: Vec::new() };
        let root = reader.parse(text, file_label)?;
        if root.tag != "mujoco" {
            return Err(error(source_name, format!("the top element is <{}>, not <mujoco>", root.tag)));
        }
        let mut compiler = Compiler { angle: std::f64::consts::PI / 180.0, eulerseq: *b"xyz", autolimits: true };
        for c in root.children.iter().filter(|c| c.tag == "compiler") {
            let bad = |m: String| error(source_name, format!("{}: {m}", c.describe()));
            match c.attr("angle") {
                None | Some("degree") => {}
                Some("radian") => compiler.angle = 1.0,
                Some(v) => return Err(bad(format!("angle=\"{v}\" must be degree or radian"))),
            }
            if let Some(s) = c.attr("eulerseq") {
                let b = s.as_bytes();
                if b.len() != 3 || !b.iter().all(|ch| b"xyzXYZ".contains(ch)) {
                    return Err(bad(format!("eulerseq=\"{s}\" must be 3 letters of x, y, z, X, Y, Z")));
                }
                compiler.eulerseq = [b[0], b[1], b[2]];
            }
            match c.attr("autolimits") {
                None | Some("true") => {}
                Some("false") => compiler.autolimits = false,
                Some(v) => return Err(bad(format!("autolimits=\"{v}\" must be true or false"))),
            }
            if let Some(v) = c.attr("coordinate").filter(|v| *v != "local") {
                return Err(bad(format!("coordinate=\"{v}\" is not supported (only local frames)")));
            }
        }
        let defaults = Defaults::new(&root, source_name)?;
        let world = Body {
            name: Some("world".into()),
            parent: 0,
            local: Isometry3::identity(),
            joints: Vec::new(),
            desc: "<worldbody>".into(),
        };
        let mut b = Builder {
            compiler,
            defaults: &defaults,
            source_name,
            bodies: vec![world],
            joints: Vec::new(),
            sites: HashMap::new(),
        };
        for wb in root.children.iter().filter(|c| c.tag == "worldbody") {
            b.walk(wb, 0, Isometry3::identity(), "main")?;
        }
        let body_id = |name: &str, el: &El, key: &str| {
            b.bodies
                .iter()
                .position(|x| x.name.as_deref() == Some(name))
                .ok_or_else(|| error(source_name, format!("{}: {key}=\"{name}\" names no body", el.describe())))
        };
        let mut connects = Vec::new();
        for eq in root.children.iter().filter(|c| c.tag == "equality") {
            for c in eq.children.iter().filter(|c| c.tag == "connect") {
                let a = Attrs::new(c, "main", &defaults, source_name)?;
                let sides = if let (Some(s1), Some(s2)) = (c.attr("site1"), c.attr("site2")) {
                    let site = |s: &str, key: &str| {
                        b.sites
                            .get(s)
                            .map(|x| Side { body: x.body, frame: x.body, point: x.pos })
                            .ok_or_else(|| a.err(format!("{key}=\"{s}\" names no site")))
                    };
                    ([site(s1, "site1")?, site(s2, "site2")?], true)
                } else if let Some(b1) = c.attr("body1") {
                    let b1 = body_id(b1, c, "body1")?;
                    let b2 = match c.attr("body2") {
                        Some(n) => body_id(n, c, "body2")?,
                        None => 0,
                    };
                    let Some(anchor) = a.vector("anchor")? else {
                        return Err(a.err("body1 is given without an anchor"));
                    };
                    // The anchor is in body1's frame; MuJoCo takes body2's point to be where it is at qpos0.
                    let side = |body| Side { body, frame: b1, point: anchor };
                    ([side(b1), side(b2)], false)
                } else {
                    return Err(a.err("needs site1 and site2, or body1 (and body2) with an anchor"));
                };
                connects.push(Connect { sides: sides.0, sites: sides.1, desc: c.describe() });
            }
        }
        let mut actuators = Vec::new();
        let joint_range = |name: &str| b.joints.iter().find(|j| j.name.as_deref() == Some(name)).and_then(|j| j.range);
        for act in root.children.iter().filter(|c| c.tag == "actuator") {
            for c in act.children.iter().filter(|c| ACTUATORS.contains(&c.tag.as_str())) {
                let a = Attrs::new(c, "main", &defaults, source_name)?;
                let Some(joint) = c.attr("joint").or_else(|| a.get("joint")) else { continue };
                let position = c.tag == "position" || (c.tag == "general" && a.get("biastype") == Some("affine"));
                // Control ranges are not angles to MuJoCo: never converted from degrees.
                let mut ctrlrange = a.limited_range("ctrlrange", "ctrllimited", compiler.autolimits, 1.0)?;
                if c.tag == "position" {
                    if let Some(r) = a.reals("inheritrange", 1)?.map(|r| r[0]).filter(|r| *r > 0.0) {
                        let Some(jr) = joint_range(joint) else {
                            return Err(a.err(format!("inheritrange needs joint \"{joint}\" to have a range")));
                        };
                        let (mid, half) = ((jr[0] + jr[1]) / 2.0, (jr[1] - jr[0]) / 2.0 * r);
                        ctrlrange = Some([mid - half, mid + half]);
                    }
                }
                let gear =
                    a.reals("gear", 6).ok().flatten().map(|g| g[0]).or_else(|| {
                        a.get("gear").and_then(|g| g.split_whitespace().next()).and_then(|g| g.parse().ok())
                    });
                actuators.push(Actuator {
                    joint: joint.to_string(),
                    position,
                    ctrlrange,
                    gear: gear.unwrap_or(1.0),
                    desc: c.describe(),
                });
            }
        }
        Ok(Model {
            source_name: source_name.to_string(),
            name: root.attr("model").map(str::to_string),
            radians: compiler.angle == 1.0,
            bodies: b.bodies,
            joints: b.joints,
            connects,
            actuators,
        })
    }

    fn err(&self, message: impl Into<String>) -> LinkageError {
        error(&self.source_name, message)
    }

    /// The bodies from `top` (excluded) down to `body` (included), top first; `None` if `body` is not below
    /// `top`.
    fn path(&self, top: usize, body: usize) -> Option<Vec<usize>> {
        let mut path = Vec::new();
        let mut b = body;
        while b != top {
            if b == 0 {
                return None;
            }
            path.push(b);
            b = self.bodies[b].parent;
        }
        path.reverse();
        Some(path)
    }

    fn joint_by_name(&self, name: &str) -> Result<usize> {
        self.joints.iter().position(|j| j.name.as_deref() == Some(name)).ok_or_else(|| {
            let hinges: Vec<&str> =
                self.joints.iter().filter(|j| j.kind == Kind::Hinge).filter_map(|j| j.name.as_deref()).collect();
            self.err(format!("no joint is named \"{name}\" (the model's named hinges: {})", hinges.join(", ")))
        })
    }

    /// Each body's pose in the frame of `top` at `qpos0`: `None` for the bodies not under it.
    fn poses_under(&self, top: usize) -> Vec<Option<Isometry3<f64>>> {
        let mut rel = vec![None; self.bodies.len()];
        rel[top] = Some(Isometry3::identity());
        // A parent comes before its children in the list.
        for b in top + 1..self.bodies.len() {
            rel[b] = rel[self.bodies[b].parent].map(|p: Isometry3<f64>| p * self.bodies[b].local);
        }
        rel
    }

    fn body_name(&self, b: usize) -> String {
        self.bodies[b].desc.clone()
    }
}

/// A crank loop's actuator: the servo hinge, the crank and the rod (shank frame at the zero configuration).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ImportedCrank {
    pub axis_point: Vector3<f64>,
    pub axis: Vector3<f64>,
    /// The crank tip at servo angle 0.
    pub crank_tip: Vector3<f64>,
    pub rod: f64,
    /// Firmware (hinge `qpos`) range.
    pub servo_range: Option<[f64; 2]>,
}

/// A slide loop's actuator: the base joint and the length map of the slide (its firmware position is the
/// slide's `qpos`: `position_sign * (length - position_zero)`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ImportedLinear {
    pub base_joint: Vector3<f64>,
    /// The lengths (base joint to the rod's connect point) at the ends of the slide's travel, ordered.
    pub stroke: [f64; 2],
    pub position_zero: f64,
    /// `+1`: the slide's `qpos` grows with the length; `-1`: it shrinks.
    pub position_sign: f64,
}

/// What drives a loop.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ImportedActuator {
    Crank(ImportedCrank),
    Linear(ImportedLinear),
}

/// One loop of the model, read as a chain: shank frame at the zero configuration, the model's units, radians.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ImportedChain {
    /// The servo hinge's or the slide's name.
    pub servo_name: Option<String>,
    pub actuator: ImportedActuator,
    /// At the joint's zero pose.
    pub foot_joint: Vector3<f64>,
    /// The actuator-side joint's travel (the rod's crank-side joint, a linear actuator's base joint); `None`:
    /// unlimited.
    pub crank_travel: Option<f64>,
    /// The rod (or the linear actuator's line) at the model's `qpos0`, foot joint to actuator-side joint,
    /// carried to servo angle 0 for a crank: the reference of the actuator-side joint's range.
    pub crank_housing: Vector3<f64>,
}

#[cfg(test)]
impl ImportedChain {
    fn crank(&self) -> &ImportedCrank {
        match &self.actuator {
            ImportedActuator::Crank(c) => c,
            ImportedActuator::Linear(_) => panic!("a linear chain"),
        }
    }

    fn linear(&self) -> &ImportedLinear {
        match &self.actuator {
            ImportedActuator::Linear(l) => l,
            ImportedActuator::Crank(_) => panic!("a crank chain"),
        }
    }
}

/// What the import reads from a model: shank frame, the model's units, radians.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Imported {
    pub name: Option<String>,
    /// The model's angles are radians.
    pub radians: bool,
    pub names: [String; 2],
    pub axis1: Vector3<f64>,
    pub axis1_point: Vector3<f64>,
    pub axis2: Vector3<f64>,
    pub offset: Vector3<f64>,
    pub chains: [ImportedChain; 2],
    /// The two foot hinges' ranges.
    pub ranges: [Option<[f64; 2]>; 2],
    pub warnings: Vec<String>,
}

/// `x` turned by `angle` about the line through `point` along the unit `axis`.
fn turn(point: &Vector3<f64>, axis: &Vector3<f64>, angle: f64, x: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = angle.sin_cos();
    point + crate::model::geometry::rotate_about(axis, c, s, &(x - point))
}

/// The point nearest to every line `(point, unit axis)`, and its largest distance from them; `None` if the
/// lines are parallel.
fn common_point(lines: &[(Vector3<f64>, Vector3<f64>)]) -> Option<(Vector3<f64>, f64)> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (p, u) in lines {
        let m = Matrix3::identity() - u * u.transpose();
        a += m;
        b += m * p;
    }
    let x = a.try_inverse()? * b;
    let spread = lines.iter().map(|(p, u)| ((x - p) - u * u.dot(&(x - p))).norm()).fold(0.0, f64::max);
    Some((x, spread))
}

/// The largest angle (radians) between a slide's axis and its linear actuator's line at `qpos0`.
const MAX_SLIDE_OFF_LINE: f64 = 1e-6;

/// `(x, y, z)`, for messages.
fn vector_text(v: &Vector3<f64>) -> String {
    format!("({}, {}, {})", short(v.x), short(v.y), short(v.z))
}

/// Why joints are not one spherical joint.
enum SphericalFault {
    /// Two or three hinges that do not cross: how (`are parallel`, `pass 1e-3 apart`).
    NotOnePoint(String),
    /// Neither one ball nor two or three hinges.
    Other,
}

/// The centre of an actuator-side spherical joint (a crank's rod joint, a linear actuator's base joint): one
/// ball's position, or the point two or three hinges pass through (to 1e-6 of their distance from the origin).
fn spherical_centre(joints: &[Joint]) -> std::result::Result<Vector3<f64>, SphericalFault> {
    if let [ball] = joints {
        if ball.kind == Kind::Ball {
            return Ok(ball.anchor);
        }
    }
    if !(2..=3).contains(&joints.len()) || joints.iter().any(|j| j.kind != Kind::Hinge) {
        return Err(SphericalFault::Other);
    }
    let lines: Vec<_> = joints.iter().map(|j| (j.anchor, j.axis)).collect();
    let size = lines.iter().map(|(p, _)| p.norm()).fold(1e-3, f64::max);
    match common_point(&lines) {
        Some((x, spread)) if spread <= 1e-6 * size => Ok(x),
        found => Err(SphericalFault::NotOnePoint(
            found.map_or("are parallel".to_string(), |f| format!("pass {:e} apart", f.1)),
        )),
    }
}

impl Model {
    /// The travel of the actuated joint `j` in its `qpos`, and the element it comes from: a position actuator's
    /// `ctrlrange` over its `gear` (MuJoCo's target for the joint's `qpos`, never converted from degrees), else
    /// the joint's own `range` (any other actuator's control is a force).
    fn actuated_range<'a>(&'a self, j: &'a Joint) -> (Option<[f64; 2]>, &'a str) {
        let from_actuator = j.name.as_deref().and_then(|n| {
            self.actuators.iter().find(|a| a.joint == n && a.position && a.ctrlrange.is_some() && a.gear != 0.0)
        });
        match from_actuator {
            Some(a) => {
                let r = a.ctrlrange.expect("filtered");
                let (x, y) = (r[0] / a.gear, r[1] / a.gear);
                (Some([x.min(y), x.max(y)]), &a.desc)
            }
            None => (j.range, &j.desc),
        }
    }

    /// The travel of the actuator-side spherical joint `joints` of the loop `c` (`None`: unlimited): a ball's
    /// range (`0 max`), or the widest cone inside the hinges' box, the least of their travels from `qpos0`, the
    /// hinge along the rod (twist, `rod_dir` at `qpos0`) aside. `names` lists the loop's joints, for messages.
    fn spherical_travel(
        &self,
        c: &Connect,
        joints: &[Joint],
        rod_dir: &Vector3<f64>,
        names: &dyn Fn() -> String,
    ) -> Result<Option<f64>> {
        if joints[0].kind == Kind::Ball {
            return match joints[0].range {
                Some(r) if !(r[1] > 0.0) => Err(self.err(format!(
                    "{}: a ball joint's range is \"0 max\" with max > 0 (got max {})",
                    joints[0].desc,
                    short(r[1])
                ))),
                r => Ok(r.map(|r| r[1])),
            };
        }
        let mut travel = Some(f64::INFINITY);
        for j in joints.iter().filter(|j| j.axis.dot(rod_dir).abs() < 0.99) {
            travel = match (travel, j.range) {
                (Some(t), Some(r)) => Some(t.min(j.reference - r[0]).min(r[1] - j.reference)),
                _ => None,
            };
        }
        match travel {
            Some(t) if !(t > 0.0) => Err(self.err(format!(
                "{}: the hinges of the rod's joint (or of a linear actuator's base joint) must be inside their \
                     range at qpos0 ({})",
                c.desc,
                names()
            ))),
            Some(t) if t.is_finite() => Ok(Some(t)),
            _ => Ok(None),
        }
    }

    fn import(&self, joint_names: [&str; 2]) -> Result<Imported> {
        let q = joint_names.map(|n| self.joint_by_name(n));
        let q = [q[0].clone()?, q[1].clone()?];
        if q[0] == q[1] {
            return Err(self.err(format!("--joints names \"{}\" twice", joint_names[0])));
        }
        for &j in &q {
            let jt = &self.joints[j];
            if jt.kind != Kind::Hinge {
                return Err(self.err(format!(
                    "{}: is a {} joint; the foot's two joints must be hinges",
                    jt.desc,
                    jt.kind.word()
                )));
            }
        }
        let [j1, j2] = [&self.joints[q[0]], &self.joints[q[1]]];
        let b1 = j1.body;
        let shank = self.bodies[b1].parent;
        if self.bodies[b1].joints.first() != Some(&q[0]) {
            let first = &self.joints[self.bodies[b1].joints[0]];
            return Err(self.err(format!(
                "{}: the joint {} comes before it in its body; the first hinge must be its body's first joint",
                j1.desc, first.desc
            )));
        }
        // From the first hinge to the second: no other joint.
        let Some(down) = self.path(shank, j2.body) else {
            return Err(self.err(format!(
                "{}: does not move with {} (it must be in its body or a body below it)",
                j2.desc, j1.desc
            )));
        };
        if down.first() != Some(&b1) {
            return Err(self.err(format!(
                "{}: does not move with {} (it must be in its body or a body below it)",
                j2.desc, j1.desc
            )));
        }
        let between: Vec<usize> =
            down.iter().flat_map(|b| self.bodies[*b].joints.iter().copied()).filter(|j| *j != q[0]).collect();
        if between.first() != Some(&q[1]) {
            let j = &self.joints[between[0]];
            return Err(self.err(format!(
                "{}: lies between {} and {}; the second hinge must follow the first",
                j.desc, j1.desc, j2.desc
            )));
        }
        if let Some(&extra) = between.get(1) {
            return Err(self.err(format!(
                "{}: the foot ({}) may have no joint after {}",
                self.joints[extra].desc,
                self.body_name(j2.body),
                j2.desc
            )));
        }
        // The foot: the second hinge's body and the bodies fixed under it.
        let foot = j2.body;
        let on_foot = |b: usize| {
            self.path(foot, b).is_some_and(|p| p.iter().all(|x| self.bodies[*x].joints.is_empty())) || b == foot
        };
        // Every pose composed from the shank down, so that a point written in the shank's frame keeps its bits.
        // The rods may hang from any body fixed to the shank (no joint between them): from `root`, the top of
        // that group, down. Poses are in the shank's frame, composed from it down where it is the top.
        let mut root = shank;
        while root != 0 && self.bodies[root].joints.is_empty() {
            root = self.bodies[root].parent;
        }
        let mut rel = self.poses_under(root);
        if root != shank {
            let to_shank = rel[shank].map(|p| p.inverse()).unwrap_or_else(Isometry3::identity);
            rel = rel.into_iter().map(|p| p.map(|p| to_shank * p)).collect();
        }
        let at = |body: usize, x: &Vector3<f64>| rel[body].map(|p| (p * nalgebra::Point3::from(*x)).coords);
        let in_shank = |j: &Joint| match rel[j.body] {
            Some(p) => {
                Joint { anchor: (p * nalgebra::Point3::from(j.anchor)).coords, axis: p.rotation * j.axis, ..j.clone() }
            }
            None => j.clone(),
        };
        let (j1, j2) = (in_shank(j1), in_shank(j2));
        // The joint at its zero pose: the first hinge turned by -ref about its axis (carrying the second), then
        // the second by -ref about its own.
        let axis1 = j1.axis;
        let axis1_point = j1.anchor;
        let zero1 = |x: &Vector3<f64>| turn(&axis1_point, &axis1, -j1.reference, x);
        let axis2 =
            crate::model::geometry::rotate_about(&axis1, (-j1.reference).cos(), (-j1.reference).sin(), &j2.axis);
        let offset = zero1(&j2.anchor);
        let foot_at_zero = |x: &Vector3<f64>| turn(&offset, &axis2, -j2.reference, &zero1(x));

        let mut warnings = Vec::new();
        let mut chains = Vec::new();
        for c in &self.connects {
            let [s0, s1] = c.sides;
            let (foot_side, rod_side) = match (on_foot(s0.body), on_foot(s1.body)) {
                (true, false) => (s0, s1),
                (false, true) => (s1, s0),
                _ => continue,
            };
            let rod_body = rod_side.body;
            let Some(path) = self.path(root, rod_body) else {
                return Err(self.err(format!(
                    "{}: its rod body {} does not hang from the shank {}",
                    c.desc,
                    self.body_name(rod_body),
                    self.body_name(shank)
                )));
            };
            if path.contains(&b1) {
                return Err(self.err(format!(
                    "{}: its rod body {} moves with the foot joint",
                    c.desc,
                    self.body_name(rod_body)
                )));
            }
            // Both sides' points are given in the frame of one of the two bodies, both under the shank.
            let (Some(foot_point), Some(rod_point)) =
                (at(foot_side.frame, &foot_side.point), at(rod_side.frame, &rod_side.point))
            else {
                return Err(self.err(format!(
                    "{}: does not join two bodies under the shank {}",
                    c.desc,
                    self.body_name(shank)
                )));
            };
            let js: Vec<Joint> =
                path.iter().flat_map(|b| self.bodies[*b].joints.iter().map(|j| in_shank(&self.joints[*j]))).collect();
            if let Some(j) = js.iter().find(|j| j.kind == Kind::Free) {
                return Err(self.err(format!(
                    "{}: a free joint in the loop of {}; a loop has a servo hinge and the rod's ball (or hinges), or \
                     a linear actuator's base joint and its slide",
                    j.desc, c.desc
                )));
            }
            let names = || js.iter().map(|j| j.desc.clone()).collect::<Vec<_>>().join(", ");
            let slides: Vec<&Joint> = js.iter().filter(|j| j.kind == Kind::Slide).collect();
            if let [first, second, ..] = slides[..] {
                return Err(self.err(format!(
                    "{}: a second slide joint in the loop of {} (after {}); a linear actuator's loop has one slide, \
                     after its base joint",
                    second.desc, c.desc, first.desc
                )));
            }
            let linear = slides.len() == 1;
            if js.len() < 2 {
                let needs = if linear { "a base joint and the slide" } else { "a servo hinge and the rod's joint" };
                return Err(self.err(format!(
                    "{}: the loop has {} joint(s) between the shank and the rod ({}); it needs {needs}",
                    c.desc,
                    js.len(),
                    names()
                )));
            }
            // The actuated joint and the actuator-side spherical joint: a servo hinge then the rod's joint, or a
            // linear actuator's base joint then its slide, the loop's last joint.
            let (actuated, spherical) = if linear {
                let at = js.iter().position(|j| j.kind == Kind::Slide).expect("one slide");
                if let Some(after) = js.get(at + 1) {
                    return Err(self.err(format!(
                        "{}: follows the slide {} in the loop of {}; a linear actuator's slide is the loop's last \
                         joint, after its base joint (a ball, or 2-3 hinges through one point)",
                        after.desc, js[at].desc, c.desc
                    )));
                }
                (&js[at], &js[..at])
            } else {
                (&js[0], &js[1..])
            };
            if !linear && actuated.kind != Kind::Hinge {
                return Err(self.err(format!(
                    "{}: the first joint below the shank in the loop of {} is a {}; the servo must be a hinge",
                    actuated.desc,
                    c.desc,
                    actuated.kind.word()
                )));
            }
            let tip = match spherical_centre(spherical) {
                Ok(x) => x,
                Err(fault) if linear => {
                    return Err(self.err(format!(
                        "{}: the base joint of the slide {} ({}) {}",
                        c.desc,
                        actuated.desc,
                        spherical.iter().map(|j| j.desc.clone()).collect::<Vec<_>>().join(", "),
                        match fault {
                            SphericalFault::NotOnePoint(how) => format!("is hinges that {how}, not through one point"),
                            SphericalFault::Other => "must be a ball, or 2-3 hinges through one point".into(),
                        }
                    )))
                }
                Err(fault) => {
                    let how = match fault {
                        SphericalFault::NotOnePoint(how) => {
                            format!(": after the servo, the rod's hinges {how}, not through one point")
                        }
                        SphericalFault::Other => {
                            "; one servo hinge, then a ball or 2-3 hinges through one point".into()
                        }
                    };
                    return Err(self.err(format!(
                        "{}: more than one hinge between the shank and the rod ({}){how}",
                        c.desc,
                        names()
                    )));
                }
            };
            // The rod's own length at qpos0: from its actuator-side joint centre to its own connect point.
            let rod = (rod_point - tip).norm();
            if !(rod > 0.0) {
                return Err(self.err(format!("{}: the rod's two points coincide", c.desc)));
            }
            let gap = (rod_point - foot_point).norm();
            if c.sites && gap > 1e-9 * rod {
                let own = if linear { "the actuator keeps its own length" } else { "the rod keeps its own length" };
                let from = if linear { "base joint" } else { "crank-side joint" };
                warnings.push(format!(
                    "{}: not closed at qpos0: its sites are {gap:.4e} apart (model units); {own} {} ({from} to its \
                     site)",
                    c.desc,
                    short(rod)
                ));
            }
            let crank_travel = self.spherical_travel(c, spherical, &((tip - rod_point) / rod), &names)?;
            let name = actuated.name.clone();
            let (range, range_from) = self.actuated_range(actuated);
            let (actuator, crank_housing) = if linear {
                let slide = actuated;
                let line = (rod_point - tip) / rod;
                let along = slide.axis.dot(&line);
                let off = slide.axis.cross(&line).norm().atan2(along.abs());
                if !(off <= MAX_SLIDE_OFF_LINE) {
                    return Err(self.err(format!(
                        "{}: its axis is {} degrees off the line from the base joint to the rod's connect point of {} \
                         at qpos0 (from {} to {}); a linear actuator's slide is along that line",
                        slide.desc,
                        short(off.to_degrees()),
                        c.desc,
                        vector_text(&tip),
                        vector_text(&rod_point)
                    )));
                }
                // The length at slide qpos q: rod + sign (q - ref), rod being the length at qpos0.
                let sign = if along > 0.0 { 1.0 } else { -1.0 };
                let length = |q: f64| rod + sign * (q - slide.reference);
                let Some([lo, hi]) = range else {
                    return Err(self.err(format!(
                        "{}: has no range, nor a position actuator with a ctrlrange; a linear actuator's stroke is its \
                         slide's travel",
                        slide.desc
                    )));
                };
                let (a, b) = (length(lo), length(hi));
                if !(lo < hi && a.min(b) > 0.0) {
                    return Err(self.err(format!(
                        "{range_from}: the slide {}'s travel [{}, {}] is the lengths [{}, {}] (base joint to the rod's \
                         connect point, model units); a stroke needs 0 < lower < upper",
                        slide.desc,
                        short(lo),
                        short(hi),
                        short(a),
                        short(b)
                    )));
                }
                let linear = ImportedLinear {
                    base_joint: tip,
                    stroke: [a.min(b), a.max(b)],
                    position_zero: rod - sign * slide.reference,
                    position_sign: sign,
                };
                // The base joint's housing is fixed on the shank.
                (ImportedActuator::Linear(linear), tip - rod_point)
            } else {
                let servo = actuated;
                let servo_range = match range {
                    Some([lo, hi]) if !(lo < hi) => {
                        return Err(self.err(format!(
                            "{range_from}: the servo {}'s travel is the single angle {} rad; a range needs lower < \
                             upper",
                            servo.desc,
                            short(lo)
                        )))
                    }
                    // A turn or more: no limit.
                    Some([lo, hi]) if hi - lo >= 2.0 * std::f64::consts::PI => None,
                    r => r,
                };
                let axis = servo.axis;
                let axis_point = servo.anchor;
                let at_zero = |x: &Vector3<f64>| turn(&axis_point, &axis, -servo.reference, x);
                let crank = ImportedCrank { axis_point, axis, crank_tip: at_zero(&tip), rod, servo_range };
                (ImportedActuator::Crank(crank), at_zero(&tip) - at_zero(&rod_point))
            };
            chains.push(ImportedChain {
                servo_name: name,
                actuator,
                foot_joint: foot_at_zero(&foot_point),
                crank_travel,
                crank_housing,
            });
        }
        let chains: [ImportedChain; 2] = chains.try_into().map_err(|c: Vec<ImportedChain>| {
            if c.is_empty() {
                self.err(format!(
                    "no loop: no equality/connect joins the foot ({}) to a body under the shank ({})",
                    self.body_name(foot),
                    self.body_name(shank)
                ))
            } else {
                self.err(format!(
                    "{} loops close on the foot ({}); a design has exactly two",
                    c.len(),
                    self.body_name(foot)
                ))
            }
        })?;
        Ok(Imported {
            name: self.name.clone(),
            radians: self.radians,
            names: joint_names.map(str::to_string),
            axis1,
            axis1_point,
            axis2,
            offset,
            chains,
            ranges: [j1.range, j2.range],
            warnings,
        })
    }
}

/// A model read as a design file, with what the reader warns of (a loop not closed at `qpos0`, a foot
/// hinge without a range).
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfImport {
    /// The design: metres, the model's angle unit (`angle_units = "rad"` for `<compiler angle="radian">`).
    pub file: DesignFile,
    /// One line each, naming the element.
    pub warnings: Vec<String>,
}

/// The grid step of an imported design's `[workspace]`: one degree at most, both ends exact.
const WORKSPACE_STEP_DEG: f64 = 1.0;

/// Import the MuJoCo model at `path` (its includes relative to its folder) as a design file whose joint is
/// the two hinges `joints` (pitch-like first). The model's contract is in docs/import.md; every refusal is
/// a [`LinkageError::Mjcf`] naming the element, or [`LinkageError::Io`] for a model file it cannot read.
pub fn import_path(path: &Path, joints: [&str; 2]) -> Result<MjcfImport> {
    let source = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| LinkageError::Io { path: source.clone(), message: e.to_string() })?;
    let base = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let label = path.file_name().map_or(source.clone(), |f| f.to_string_lossy().into_owned());
    let model = Model::read(&text, &base, &source, &label)?;
    model.design(model.import(joints)?)
}

/// [`import_path`] of a model given as text, its includes relative to `base`.
pub fn import_str(xml: &str, base: &Path, joints: [&str; 2]) -> Result<MjcfImport> {
    let model = Model::read(xml, base, "<mjcf>", "<mjcf>")?;
    model.design(model.import(joints)?)
}

#[cfg(test)]
fn read_path(path: &Path, joints: [&str; 2]) -> Result<Imported> {
    let text = std::fs::read_to_string(path).expect("a test model");
    let label = path.file_name().expect("a file").to_string_lossy().into_owned();
    Model::read(&text, path.parent().expect("a folder"), &path.display().to_string(), &label)?.import(joints)
}

#[cfg(test)]
fn read_str(xml: &str, base: &Path, joints: [&str; 2]) -> Result<Imported> {
    Model::read(xml, base, "<mjcf>", "<mjcf>")?.import(joints)
}

impl Model {
    /// The design file of what [`Model::import`] read, checked by building its linkage and grid.
    fn design(&self, m: Imported) -> Result<MjcfImport> {
        let mut warnings = m.warnings;
        let unit = |rad: f64| if m.radians { design_file::tidy(rad) } else { design_file::degrees(rad) };
        let arr = |v: &Vector3<f64>| [v.x, v.y, v.z].map(design_file::tidy);
        let limit = |t: Option<f64>| match t {
            Some(t) if t < std::f64::consts::PI => LimitValue::Angle(unit(t)),
            _ => LimitValue::Word("none".into()),
        };
        let chain: Vec<ChainFile> = m
            .chains
            .iter()
            .map(|c| match &c.actuator {
                ImportedActuator::Crank(k) => ChainFile {
                    axis_point: Some(arr(&k.axis_point)),
                    axis: Some(arr(&k.axis)),
                    crank_tip: Some(arr(&k.crank_tip)),
                    rod: Some(k.rod),
                    servo_range_deg: k.servo_range.map(|r| r.map(unit)),
                    servo_name: c.servo_name.clone(),
                    ..ChainFile::of_kind(crate::ChainKind::Crank, arr(&c.foot_joint))
                },
                // The firmware position is the slide's qpos: the defaults (0 and 1) are left out.
                ImportedActuator::Linear(l) => ChainFile {
                    base_joint: Some(arr(&l.base_joint)),
                    stroke: Some(l.stroke.map(design_file::tidy)),
                    position_zero: Some(design_file::tidy(l.position_zero)).filter(|z| *z != 0.0),
                    position_sign: Some(l.position_sign).filter(|s| *s != 1.0),
                    servo_name: c.servo_name.clone(),
                    ..ChainFile::of_kind(crate::ChainKind::Linear, arr(&c.foot_joint))
                },
            })
            .collect();
        let pi = std::f64::consts::PI;
        let mut ends = |k: usize| {
            let name = &m.names[k];
            match m.ranges[k] {
                None => {
                    warnings.push(format!(
                        "the foot hinge \"{name}\" has no range: the workspace box takes [-180, 180] degrees"
                    ));
                    [-pi, pi]
                }
                Some([lo, hi]) if lo < -pi || hi > pi => {
                    warnings.push(format!(
                        "the foot hinge \"{name}\"'s range [{}, {}] rad goes beyond half a turn: the workspace box \
                         takes it within [-180, 180] degrees",
                        short(lo),
                        short(hi)
                    ));
                    [lo.max(-pi), hi.min(pi)]
                }
                Some(r) => r,
            }
        };
        let (q1, q2) = (ends(0), ends(1));
        let mut file = DesignFile {
            name: m.name.clone(),
            units: "m".into(),
            angle_units: if m.radians { "rad" } else { "deg" }.into(),
            // A model does not say which way its frame faces on the robot: the user declares it.
            anatomy: None,
            joint: JointFile {
                axis1: arr(&m.axis1),
                axis2: arr(&m.axis2),
                offset: arr(&m.offset),
                axis1_point: arr(&m.axis1_point),
                names: m.names.clone(),
            },
            chain,
            limits: Some(LimitsFile {
                joint_deg: Some(LimitValue::Word("none".into())),
                chain: m
                    .chains
                    .iter()
                    .map(|c| ChainLimitsFile {
                        crank_joint_deg: Some(limit(c.crank_travel)),
                        // A connect is a point constraint: MuJoCo does not limit it.
                        foot_joint_deg: Some(LimitValue::Word("none".into())),
                        crank_housing: None,
                        foot_housing: None,
                    })
                    .collect(),
            }),
            workspace: Some(WorkspaceFile {
                q1_deg: q1.map(unit),
                q2_deg: q2.map(unit),
                step_deg: Some(unit(WORKSPACE_STEP_DEG.to_radians())),
                n: None,
            }),
            optimize: None,
        };
        let invalid = |e: LinkageError| self.err(format!("the imported design is not a valid linkage: {e}"));
        // The crank-side housing is the rod at qpos0 (a ball's reference orientation), written where it is not
        // the design file's default (the rod at the neutral pose) and the joint is limited.
        let linkage = file.linkage().map_err(invalid)?;
        let joint = linkage.joint();
        for (k, c) in m.chains.iter().enumerate() {
            let own = joint.in_joint_frame(&c.crank_housing.normalize());
            let default = linkage.crank_housing_at_zero[k];
            if c.crank_travel.is_some_and(|t| t < pi) && (own - default).norm() > 1e-12 {
                if let Some(limits) = file.limits.as_mut() {
                    limits.chain[k].crank_housing = Some(arr(&c.crank_housing.normalize()));
                }
            }
        }
        file.linkage().map_err(invalid)?;
        file.workspace_settings().map_err(invalid)?;
        Ok(MjcfImport { file, warnings })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn data(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mjcf").join(name)
    }

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    fn close(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        (a - b).norm() < 1e-15
    }

    /// An import's error message.
    fn refusal(xml: &str, joints: [&str; 2]) -> String {
        match read_str(xml, Path::new("."), joints) {
            Err(LinkageError::Mjcf { message, .. }) => message,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn right_ankle_reads_as_written() {
        let m = read_path(&data("right_ankle.xml"), ["ankle_pitch", "ankle_roll"]).unwrap();
        assert_eq!(m.names, ["ankle_pitch".to_string(), "ankle_roll".to_string()]);
        assert_eq!(m.name.as_deref(), Some("right_ankle"));
        assert!(close(&m.axis1, &v(0.0, 1.0, 0.0)) && close(&m.axis2, &v(1.0, 0.0, 0.0)));
        assert!(close(&m.axis1_point, &v(0.0, 0.0, -0.32)) && close(&m.offset, &v(0.0, 0.0, -0.32)), "{m:?}");
        let [c1, c2] = &m.chains;
        assert_eq!(c1.servo_name.as_deref(), Some("servo_upper"));
        assert!(close(&c1.crank().axis_point, &v(-0.03, 0.035, -0.11)) && close(&c1.crank().axis, &v(0.0, 1.0, 0.0)));
        assert!(close(&c1.crank().crank_tip, &v(-0.065, 0.035, -0.11)));
        assert!(close(&c1.foot_joint, &v(-0.045, 0.035, -0.30)));
        assert!((c1.crank().rod - (0.02f64.powi(2) + 0.19f64.powi(2)).sqrt()).abs() < 1e-15);
        // The actuator's ctrlrange, as MuJoCo keeps it (not converted from degrees); the ball's range in degrees.
        assert_eq!(c1.crank().servo_range, Some([-1.0, 1.0]));
        assert_eq!(c1.crank_travel, Some(30f64.to_radians()));
        // The second loop is written from the foot side, on a body fixed under the foot.
        assert_eq!(c2.servo_name.as_deref(), Some("servo_lower"));
        assert!(close(&c2.crank().crank_tip, &v(-0.065, -0.035, -0.16)));
        assert!(close(&c2.foot_joint, &v(-0.045, -0.035, -0.30)));
        assert!((c2.crank().rod - (0.02f64.powi(2) + 0.14f64.powi(2)).sqrt()).abs() < 1e-15);
        // No ctrlrange: the hinge's range.
        assert_eq!(c2.crank().servo_range, Some([-50f64.to_radians(), 70f64.to_radians()]));
        assert_eq!(c2.crank_travel, None);
        assert_eq!(
            m.ranges,
            [Some([-40f64.to_radians(), 25f64.to_radians()]), Some([-20f64.to_radians(), 20f64.to_radians()])]
        );
        assert!(m.warnings.is_empty());
    }

    #[test]
    fn site_connects_offset_joint_and_universal_rod_joint() {
        let m = read_path(&data("offset_sites.xml"), ["pitch", "roll"]).unwrap();
        // The shank is at (0.1, 0.2, 0.5) in the world: every point is relative to it.
        assert!(close(&m.axis1_point, &v(0.0, 0.0, -0.3)) && close(&m.offset, &v(0.0, 0.0, -0.312)));
        let [c1, c2] = &m.chains;
        assert!(close(&c1.crank().crank_tip, &v(-0.07, 0.03, -0.08)) && close(&c1.foot_joint, &v(-0.05, 0.03, -0.29)));
        assert!(
            close(&c2.crank().crank_tip, &v(-0.07, -0.03, -0.14)) && close(&c2.foot_joint, &v(-0.05, -0.03, -0.29))
        );
        assert!((c2.crank().rod - (0.02f64.powi(2) + 0.15f64.powi(2)).sqrt()).abs() < 1e-15);
        // A motor's ctrlrange is a torque: the hinge's range; no range and a position actuator's ctrlrange.
        assert_eq!(c1.crank().servo_range, Some([-1.2, 1.2]));
        assert_eq!(c2.crank().servo_range, Some([-0.9, 1.1]));
        // Radians; the universal joint's travel is the least of its hinges' travels from qpos0.
        assert_eq!(c1.crank_travel, Some(0.5));
        assert_eq!(c2.crank_travel, Some(0.4));
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    #[test]
    fn a_model_open_at_qpos0_keeps_its_rod_and_warns() {
        let closed = read_path(&data("offset_sites.xml"), ["pitch", "roll"]).unwrap();
        let open = read_path(&data("open_sites.xml"), ["pitch", "roll"]).unwrap();
        assert_eq!(open.chains[0].crank().rod, closed.chains[0].crank().rod);
        assert!(close(&open.chains[0].foot_joint, &v(-0.049, 0.03, -0.29)));
        assert_eq!(open.warnings.len(), 1, "{:?}", open.warnings);
        assert!(open.warnings[0].contains("loop_a") && open.warnings[0].contains("1.0000e-3"), "{}", open.warnings[0]);
    }

    #[test]
    fn refs_turn_the_crank_and_the_foot_back_to_qpos_zero() {
        let plain = read_path(&data("right_ankle.xml"), ["ankle_pitch", "ankle_roll"]).unwrap();
        let m = read_path(&data("refs.xml"), ["ankle_pitch", "ankle_roll"]).unwrap();
        let y = Vector3::y();
        let (s1, s2) = (plain.chains[0].crank().axis_point, plain.axis1_point);
        assert!(close(
            &m.chains[0].crank().crank_tip,
            &turn(&s1, &y, -15f64.to_radians(), &plain.chains[0].crank().crank_tip)
        ));
        assert!(close(&m.chains[1].crank().crank_tip, &plain.chains[1].crank().crank_tip));
        // The roll axis at qpos = 0 is turned back with the pitch; the foot by both.
        let axis2 = turn(&Vector3::zeros(), &y, -10f64.to_radians(), &Vector3::x());
        assert!(close(&m.axis2, &axis2));
        for k in 0..2 {
            let f =
                turn(&s2, &axis2, 5f64.to_radians(), &turn(&s2, &y, -10f64.to_radians(), &plain.chains[k].foot_joint));
            assert!(close(&m.chains[k].foot_joint, &f), "chain {k}");
            assert!((m.chains[k].crank().rod - plain.chains[k].crank().rod).abs() < 1e-15);
        }
        // The rod at qpos0, carried to servo angle 0 with the crank.
        let h = plain.chains[0].crank().crank_tip - plain.chains[0].foot_joint;
        assert!(close(&m.chains[0].crank_housing, &turn(&Vector3::zeros(), &y, -15f64.to_radians(), &h)));
    }

    #[test]
    fn left_leg_is_the_right_mirrored() {
        let r = read_path(&data("right_ankle.xml"), ["ankle_pitch", "ankle_roll"]).unwrap();
        let l = read_path(&data("left_ankle.xml"), ["ankle_pitch", "ankle_roll"]).unwrap();
        let mirror = |p: &Vector3<f64>| v(p.x, -p.y, p.z);
        for k in 0..2 {
            assert!(close(&l.chains[k].crank().crank_tip, &mirror(&r.chains[k].crank().crank_tip)));
            assert!(close(&l.chains[k].foot_joint, &mirror(&r.chains[k].foot_joint)));
            assert_eq!(l.chains[k].crank().rod, r.chains[k].crank().rod);
        }
    }

    const LOOP: &str = r#"<mujoco>
  <compiler angle="radian"/>
  <worldbody>
    <body name="shank">
      <body name="cross" pos="0 0 -0.3"><joint name="pitch" axis="0 1 0"/>
        <body name="foot"><joint name="roll" axis="1 0 0"/><JOINT3/></body>
      </body>
      <body name="crank1" pos="-0.04 0.03 -0.08"><joint name="servo1" axis="0 1 0"/><EXTRA/>
        <body name="rod1" pos="-0.03 0 0"><ROD1/></body>
      </body>
      <body name="crank2" pos="-0.04 -0.03 -0.14"><joint name="servo2" axis="0 1 0"/>
        <body name="rod2" pos="-0.03 0 0"><joint name="ball2" type="ball"/></body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect body1="rod1" body2="foot" anchor="0.02 0 -0.21"/>
    <connect body1="rod2" body2="foot" anchor="0.02 0 -0.15"/>
  </equality>
</mujoco>"#;

    fn loop_model(rod1: &str, extra: &str, joint3: &str) -> String {
        LOOP.replace("<ROD1/>", rod1).replace("<EXTRA/>", extra).replace("<JOINT3/>", joint3)
    }

    #[test]
    fn refusals_name_the_element_and_the_fault() {
        let ball = r#"<joint name="ball1" type="ball"/>"#;
        let ok = loop_model(ball, "", "");
        assert!(read_str(&ok, Path::new("."), ["pitch", "roll"]).is_ok());
        let m = refusal(&ok, ["pitch", "yaw"]);
        assert!(m.contains("no joint is named \"yaw\"") && m.contains("pitch, roll, servo1"), "{m}");
        let m = refusal(&ok, ["pitch", "ball2"]);
        assert!(m.contains("ball2") && m.contains("is a ball joint"), "{m}");
        let m = refusal(&ok, ["servo1", "roll"]);
        assert!(m.contains("roll") && m.contains("does not move with"), "{m}");
        let m = refusal(&loop_model(ball, r#"<joint name="servo1b" axis="0 0 1"/>"#, ""), ["pitch", "roll"]);
        assert!(m.contains("more than one hinge between the shank and the rod") && m.contains("servo1b"), "{m}");
        // A slide after the servo hinge: a linear actuator whose base joint would be a single hinge.
        let m = refusal(&loop_model(r#"<joint name="slider" type="slide"/>"#, "", ""), ["pitch", "roll"]);
        assert!(m.contains("slider") && m.contains("servo1") && m.contains("must be a ball"), "{m}");
        let two_apart = r#"<joint name="u1" axis="1 0 0"/><joint name="u2" axis="0 1 0" pos="0 0 0.001"/>"#;
        let m = refusal(&loop_model(two_apart, "", ""), ["pitch", "roll"]);
        assert!(m.contains("not through one point") && m.contains("u2"), "{m}");
        let m = refusal(&loop_model(ball, "", r#"<joint name="toe" axis="0 1 0"/>"#), ["pitch", "roll"]);
        assert!(m.contains("toe") && m.contains("no joint after"), "{m}");
        let no_loops = ok.replace("<connect", "<weld");
        let m = refusal(&no_loops, ["pitch", "roll"]);
        assert!(m.starts_with("no loop"), "{m}");
        let m = refusal("<mujoco><worldbody><body></worldbody></mujoco>", ["pitch", "roll"]);
        assert!(m.contains("malformed XML") && m.contains("1:"), "{m}");
        let m = refusal(
            &ok.replace("<compiler angle=\"radian\"/>", "<include file=\"no/such/file.xml\"/>"),
            ["pitch", "roll"],
        );
        assert!(m.contains("<include>") && m.contains("cannot read") && m.contains("no/such/file.xml"), "{m}");
        let m =
            refusal(&ok.replace("<joint name=\"pitch\"", "<joint class=\"nope\" name=\"pitch\""), ["pitch", "roll"]);
        assert!(m.contains("class \"nope\" is not defined"), "{m}");
        let m = refusal(&ok.replace("axis=\"0 1 0\"/>", "axis=\"0 1\"/>"), ["pitch", "roll"]);
        assert!(m.contains("axis=\"0 1\" must be 3 numbers") || m.contains("must be 3 finite numbers"), "{m}");
    }

    /// A linear loop (`cyl1` on a base joint, `rod1` on the slide `act1`) and LOOP's crank chain 2.
    const LINEAR: &str = r#"<mujoco>
  <compiler angle="radian"/>
  <worldbody>
    <body name="shank">
      <body name="cross" pos="0 0 -0.3"><joint name="pitch" axis="0 1 0"/>
        <body name="foot"><joint name="roll" axis="1 0 0"/></body>
      </body>
      <body name="cyl1" pos="-0.04 0.03 -0.02"><BASE/>
        <body name="rod1"><SLIDE/></body>
      </body>
      <body name="crank2" pos="-0.04 -0.03 -0.14"><joint name="servo2" axis="0 1 0"/>
        <body name="rod2" pos="-0.03 0 0"><joint name="ball2" type="ball"/></body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect body1="rod1" body2="foot" anchor="-0.01 0 -0.28"/>
    <connect body1="rod2" body2="foot" anchor="0.02 0 -0.15"/>
  </equality>
  <actuator><ACTUATOR/></actuator>
</mujoco>"#;

    fn linear_model(base: &str, slide: &str, actuator: &str) -> String {
        LINEAR.replace("<BASE/>", base).replace("<SLIDE/>", slide).replace("<ACTUATOR/>", actuator)
    }

    const BALL1: &str = r#"<joint name="base1" type="ball" range="0 0.4"/>"#;

    /// A slide along the line from the base joint to the connect point is a linear chain: the base joint and the
    /// foot joint at the zero pose, the stroke the slide's range as lengths (L = L0 + sign (q - ref), L0 the
    /// centre distance at qpos0), and the firmware position the slide's qpos (`sign (L - zero)`).
    #[test]
    fn a_slide_along_the_line_is_a_linear_chain() {
        let l0 = (0.01f64.powi(2) + 0.28f64.powi(2)).sqrt();
        for (axis, sign) in [("-0.01 0 -0.28", 1.0), ("0.02 0 0.56", -1.0)] {
            let slide = format!(r#"<joint name="act1" type="slide" axis="{axis}" ref="0.1" range="0.05 0.12"/>"#);
            let m = read_str(&linear_model(BALL1, &slide, ""), Path::new("."), ["pitch", "roll"]).unwrap();
            let c = &m.chains[0];
            let l = c.linear();
            assert_eq!(c.servo_name.as_deref(), Some("act1"));
            assert!(close(&l.base_joint, &v(-0.04, 0.03, -0.02)) && close(&c.foot_joint, &v(-0.05, 0.03, -0.30)));
            let length = |q: f64| l0 + sign * (q - 0.1);
            let ends = [length(0.05), length(0.12)];
            let stroke = [ends[0].min(ends[1]), ends[0].max(ends[1])];
            assert!((l.stroke[0] - stroke[0]).abs() < 1e-15 && (l.stroke[1] - stroke[1]).abs() < 1e-15, "{l:?}");
            assert_eq!(l.position_sign, sign);
            // The firmware position sign (L - zero) is the slide's qpos.
            for q in [0.05, 0.1, 0.12] {
                assert!((sign * (length(q) - l.position_zero) - q).abs() < 1e-15, "{q}: {l:?}");
            }
            assert_eq!(c.crank_travel, Some(0.4));
            assert!(close(&c.crank_housing, &v(0.01, 0.0, 0.28)));
            assert!(m.chains[1].crank().rod > 0.0);
        }
        // A position actuator's ctrlrange over its gear is the slide's travel, as a servo's.
        let slide = r#"<joint name="act1" type="slide" axis="-0.01 0 -0.28" range="-0.05 0.05"/>"#;
        let act = r#"<position joint="act1" kp="1e5" gear="2" ctrlrange="-0.02 0.04"/>"#;
        let m = read_str(&linear_model(BALL1, slide, act), Path::new("."), ["pitch", "roll"]).unwrap();
        let l = m.chains[0].linear();
        assert!((l.stroke[0] - (l0 - 0.01)).abs() < 1e-15 && (l.stroke[1] - (l0 + 0.02)).abs() < 1e-15, "{l:?}");
        // Two hinges through one point are the base joint; the file holds a linear chain in metres.
        let hinges =
            r#"<joint name="u1" axis="0 1 0" range="-0.3 0.3"/><joint name="u2" axis="1 0 0" range="-0.2 0.5"/>"#;
        let slide = r#"<joint name="act1" type="slide" axis="-0.01 0 -0.28" range="-0.05 0.05"/>"#;
        let f = import_str(&linear_model(hinges, slide, ""), Path::new("."), ["pitch", "roll"]).unwrap().file;
        let c = &f.chain[0];
        assert_eq!(c.kind, crate::ChainKind::Linear);
        assert_eq!(c.base_joint, Some([-0.04, 0.03, -0.02]));
        assert!(close(&Vector3::from(c.foot_joint), &v(-0.05, 0.03, -0.30)), "{:?}", c.foot_joint);
        assert_eq!((c.position_zero, c.position_sign), (Some(l0), None));
        assert_eq!(f.chain[1].kind, crate::ChainKind::Crank);
        assert_eq!(f.limits.as_ref().unwrap().chain[0].crank_joint_deg, Some(LimitValue::Angle(0.2)));
    }

    #[test]
    fn bad_linear_loops_are_refused_naming_the_element_and_the_value() {
        let slide = |attrs: &str| format!(r#"<joint name="act1" type="slide" {attrs}/>"#);
        let along = r#"axis="-0.01 0 -0.28""#;
        let ranged = format!("{along} range=\"-0.05 0.05\"");
        let bad = |base: &str, slide: &str| refusal(&linear_model(base, slide, ""), ["pitch", "roll"]);
        assert!(read_str(&linear_model(BALL1, &slide(&ranged), ""), Path::new("."), ["pitch", "roll"]).is_ok());
        let m = bad(BALL1, &slide(along));
        assert!(m.contains("<joint name=\"act1\">") && m.contains("has no range"), "{m}");
        // The axis straight down, atan(0.01 / 0.28) off the line.
        let m = bad(BALL1, &slide(r#"axis="0 0 -1" range="-0.05 0.05""#));
        let off = (0.01f64 / 0.28).atan().to_degrees();
        assert!(m.contains("act1") && m.contains(&format!("{} degrees off the line", short(off))), "{m}");
        let two = format!(r#"{}<joint name="act1b" type="slide" {ranged}/>"#, slide(&ranged));
        let m = bad(BALL1, &two);
        assert!(m.contains("act1b") && m.contains("a second slide joint") && m.contains("act1"), "{m}");
        let m = bad(&slide(&ranged), r#"<joint name="ball1" type="ball"/>"#);
        assert!(m.contains("ball1") && m.contains("follows the slide"), "{m}");
        let m = bad("", &slide(&ranged));
        assert!(m.contains("1 joint(s)") && m.contains("a base joint and the slide"), "{m}");
        // No joint at all between the shank and the connect.
        let m = refusal(
            &linear_model(BALL1, &slide(&ranged), "").replacen("body1=\"rod1\"", "body1=\"shank\"", 1),
            ["pitch", "roll"],
        );
        assert!(m.contains("0 joint(s)") && m.contains("a servo hinge and the rod's joint"), "{m}");
        let m = bad(r#"<joint name="h1" axis="0 1 0"/>"#, &slide(&ranged));
        assert!(m.contains("base joint of the slide") && m.contains("h1") && m.contains("must be a ball"), "{m}");
        let outside = r#"<joint name="u1" axis="0 1 0" range="0.1 0.3"/><joint name="u2" axis="1 0 0" range="-1 1"/>"#;
        let m = bad(outside, &slide(&ranged));
        assert!(m.contains("u1") && m.contains("inside their range at qpos0"), "{m}");
        let apart = r#"<joint name="u1" axis="1 0 0"/><joint name="u2" axis="0 1 0" pos="0 0 0.001"/>"#;
        let m = bad(apart, &slide(&ranged));
        assert!(m.contains("u2") && m.contains("not through one point"), "{m}");
        let m = bad(BALL1, &slide(&format!("{along} range=\"-0.5 0.05\"")));
        assert!(m.contains("act1") && m.contains("[-0.5, 0.05]") && m.contains("0 < lower"), "{m}");
    }

    #[test]
    fn unlimited_foot_hinges_give_a_half_turn_box_and_a_warning() {
        let xml = loop_model(r#"<joint name="ball1" type="ball"/>"#, "", "");
        let m = import_str(&xml, Path::new("."), ["pitch", "roll"]).unwrap();
        assert_eq!(m.warnings.len(), 2, "{:?}", m.warnings);
        assert!(m.warnings[0].contains("\"pitch\" has no range") && m.warnings[1].contains("\"roll\""));
        let w = m.file.workspace_settings().unwrap();
        assert_eq!((w.grid.phi1.min, w.grid.phi1.len), (-PI, 361));
        // A range beyond half a turn is cut to it.
        let wide = xml.replace(r#"axis="1 0 0"/>"#, r#"axis="1 0 0" range="-4 0.5"/>"#);
        let m = import_str(&wide, Path::new("."), ["pitch", "roll"]).unwrap();
        assert!(m.warnings[1].contains("beyond half a turn"), "{:?}", m.warnings);
        assert_eq!(m.file.workspace.unwrap().q2_deg, [-PI, 0.5]);
    }

    #[test]
    fn orientation_forms_follow_mujoco() {
        let body = |orient: &str| {
            let xml = format!(
                r#"<mujoco><compiler eulerseq="zYx"/><worldbody><body name="b" {orient}/></worldbody></mujoco>"#
            );
            let m = Model::read(&xml, Path::new("."), "t", "t").unwrap();
            m.bodies[1].local.rotation
        };
        let about = |axis: Vector3<f64>, deg: f64| {
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), deg * PI / 180.0)
        };
        let same = |a: UnitQuaternion<f64>, b: UnitQuaternion<f64>| a.angle_to(&b) < 1e-12;
        assert!(same(body(r#"quat="0 0 0 2""#), about(Vector3::z(), 180.0)));
        assert!(same(body(r#"axisangle="1 1 0 30""#), about(v(1.0, 1.0, 0.0), 30.0)));
        // z about the turning frame, then Y about the parent's, then x about the turning frame.
        let e = about(Vector3::y(), 20.0) * about(Vector3::z(), 30.0) * about(Vector3::x(), 40.0);
        assert!(same(body(r#"euler="30 20 40""#), e));
        let xy = body(r#"xyaxes="0 1 0 -1 0.5 0""#);
        assert!(same(xy, about(Vector3::z(), 90.0)));
        assert!(same(body(r#"zaxis="1 0 0""#), about(Vector3::y(), 90.0)));
        assert!(same(body(r#"zaxis="0 0 -3""#), about(Vector3::x(), 180.0)));
    }
}
