//! Saved networks: versioned RON documents holding everything the imitator learned and everything needed
//! to reproduce with it — both DRAMA networks (units, τ, w, decay, floor), the M1–PM and cerebellum–PM
//! projections, PM's node table, the parameters, the skeleton's identity and the scene it came from
//! (name, path, seed and its full text). Writes are atomic ([`crate::fsutil`]): an interrupted save
//! leaves the previous file as it was. Loading never panics: every problem is an error naming the file,
//! the line and column, and what was expected; every size the file declares is checked against the
//! model's bounds before anything is built from it.
//!
//! ```ron
//! (
//!     format_version: 2,
//!     skeleton: "mimesis-humanoid-65dof-v1",
//!     scene: (name: "Sequence 1", path: "scenes/sequence1.ron", seed: 1, text: "…"),
//!     saved_at_tick: 1801,
//!     parameters: (epsilon: 0.1, theta: 2.0, …),
//!     premotor: (decay: 0.0, floor: 0.01, units: 17, nodes: [Innate("walk"), …, Learned],
//!                links: [], m1_up: [(from: 12, to: 12, tau: 0.44, weight: 3.0), …], m1_down: [...],
//!                triggers: [...]),
//!     cerebellum: (decay: 0.94, floor: 1e-13, units: 5,
//!                  links: [(from: 0, to: 1, tau: 0.02, weight: 3.0, spread: 0.0), …],
//!                  pm_up: [...], pm_down: [...], moments: [50.0, 150.0, …], seen: [3, 3, …]),
//! )
//! ```

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::body::primitives::PRIMITIVES;
use crate::body::skeleton::SKELETON_ID;
use crate::brain::{cerebellum, premotor};
use crate::fsutil::{AtomicFile, fmt_f64};
use crate::params::Params;

mod snapshot;
pub use snapshot::{install, largest_network, restore, take};

/// The save format this build writes. 2: the cerebellum's units carry their moments and sightings
/// (`moments`, `seen`) and links their spread (`spread`, for adaptive windows). 3: the network is a
/// repertoire of named skills (`cerebellum.skills`: each skill's name, the scene it was learned from,
/// its cerebellar units and the PM nodes they lead to). Older files are read and migrated
/// ([`migrate_v1`], [`migrate_v2`]).
pub const FORMAT_VERSION: u32 = 3;
/// The oldest save format this build reads.
pub const OLDEST_VERSION: u32 = 1;
/// Largest save file read (bytes).
pub const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;
/// Number of M1 cells the projections connect (two per DOF).
pub const M1_CELLS: usize = 130;

/// One learned link.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedLink {
    pub from: usize,
    pub to: usize,
    pub tau: f64,
    pub weight: f64,
    /// The spread of the ratios the link observed (Welford's M2; format 2, 0 in older files).
    #[serde(default)]
    pub spread: f64,
}

/// Where the network came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneOrigin {
    pub name: String,
    pub path: String,
    pub seed: u64,
    /// The scene file's text as it was when the network learned.
    pub text: String,
}

/// A PM node's kind, by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SavedNode {
    Innate(String),
    Learned,
}

/// The premotor network and its projections.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedPremotor {
    pub decay: f64,
    pub floor: f64,
    pub units: usize,
    pub nodes: Vec<SavedNode>,
    /// PM ↔ PM links (none unless `premotor_decay` > 0).
    pub links: Vec<SavedLink>,
    /// M1 cell → PM node.
    pub m1_up: Vec<SavedLink>,
    /// PM node → M1 cell.
    pub m1_down: Vec<SavedLink>,
    /// PM node → M1 trigger neuron.
    pub triggers: Vec<SavedLink>,
}

/// The cerebellum and its projection with PM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedCerebellum {
    pub decay: f64,
    pub floor: f64,
    pub units: usize,
    pub links: Vec<SavedLink>,
    /// Cerebellar unit → PM node.
    pub pm_up: Vec<SavedLink>,
    /// PM node → cerebellar unit.
    pub pm_down: Vec<SavedLink>,
    /// Each unit's moment: when its movement starts in the repetition (ticks; format 2).
    #[serde(default)]
    pub moments: Vec<f64>,
    /// In how many repetitions each unit's movement was seen (format 2).
    #[serde(default)]
    pub seen: Vec<u32>,
    /// The skills learned, in the order learned (format 3): every unit belongs to exactly one.
    #[serde(default)]
    pub skills: Vec<SavedSkill>,
}

/// One learned skill (format 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedSkill {
    pub name: String,
    /// The scene it was learned from (its file name without `.ron`).
    #[serde(default)]
    pub learned_from: String,
    /// Its cerebellar units.
    pub units: Vec<usize>,
    /// The PM nodes its units lead to (for readers; rebuilt from the links when loaded).
    #[serde(default)]
    pub pm_nodes: Vec<usize>,
}

/// A save file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SaveFile {
    pub format_version: u32,
    pub skeleton: String,
    pub scene: Option<SceneOrigin>,
    /// The tick at the end of observation, when the network was saved.
    pub saved_at_tick: u64,
    pub parameters: Params,
    pub premotor: SavedPremotor,
    pub cerebellum: SavedCerebellum,
}

/// A located problem with a save file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}{location}: {message}")]
pub struct SaveError {
    pub file: String,
    pub location: String,
    pub message: String,
}

/// Write a save file atomically (the previous file survives any failure).
pub fn save(path: &Path, file: &SaveFile) -> Result<(), SaveError> {
    let err = |e: String| SaveError {
        file: path.display().to_string(),
        location: String::new(),
        message: e,
    };
    let mut out = AtomicFile::create(path).map_err(|e| err(format!("cannot write: {e}")))?;
    write_ron(out.writer(), file).map_err(|e| err(format!("cannot write: {e}")))?;
    out.commit().map_err(|e| err(format!("cannot write: {e}")))
}

/// Stream the document (links one per line, numbers in shortest round-trip form).
fn write_ron(w: &mut impl Write, f: &SaveFile) -> std::io::Result<()> {
    let pretty = ron::ser::PrettyConfig::default();
    let value = |v: &dyn erased::Ser| -> std::io::Result<String> { v.ron(&pretty) };
    writeln!(w, "// Mimesis saved network (see README: Saved networks)")?;
    writeln!(w, "(")?;
    writeln!(w, "    format_version: {},", f.format_version)?;
    writeln!(w, "    skeleton: {},", value(&f.skeleton)?)?;
    writeln!(
        w,
        "    scene: {},",
        value(&f.scene)?.replace('\n', "\n    ")
    )?;
    writeln!(w, "    saved_at_tick: {},", f.saved_at_tick)?;
    writeln!(
        w,
        "    parameters: {},",
        value(&f.parameters)?.replace('\n', "\n    ")
    )?;
    let links = |w: &mut dyn Write, name: &str, list: &[SavedLink]| -> std::io::Result<()> {
        writeln!(w, "        {name}: [")?;
        for l in list {
            writeln!(
                w,
                "            (from: {}, to: {}, tau: {}, weight: {}, spread: {}),",
                l.from,
                l.to,
                fmt_f64(l.tau),
                fmt_f64(l.weight),
                fmt_f64(l.spread)
            )?;
        }
        writeln!(w, "        ],")
    };
    let p = &f.premotor;
    writeln!(w, "    premotor: (")?;
    writeln!(
        w,
        "        decay: {},\n        floor: {},\n        units: {},",
        fmt_f64(p.decay),
        fmt_f64(p.floor),
        p.units
    )?;
    writeln!(w, "        nodes: {},", value(&p.nodes)?.replace('\n', " "))?;
    links(w, "links", &p.links)?;
    links(w, "m1_up", &p.m1_up)?;
    links(w, "m1_down", &p.m1_down)?;
    links(w, "triggers", &p.triggers)?;
    writeln!(w, "    ),")?;
    let c = &f.cerebellum;
    writeln!(w, "    cerebellum: (")?;
    writeln!(
        w,
        "        decay: {},\n        floor: {},\n        units: {},",
        fmt_f64(c.decay),
        fmt_f64(c.floor),
        c.units
    )?;
    links(w, "links", &c.links)?;
    links(w, "pm_up", &c.pm_up)?;
    links(w, "pm_down", &c.pm_down)?;
    let moments: Vec<String> = c.moments.iter().map(|&m| fmt_f64(m)).collect();
    writeln!(w, "        moments: [{}],", moments.join(", "))?;
    writeln!(w, "        seen: {},", value(&c.seen)?.replace('\n', " "))?;
    let list = |v: &[usize]| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    writeln!(w, "        skills: [")?;
    for k in &c.skills {
        writeln!(
            w,
            "            (name: {}, learned_from: {}, units: {}, pm_nodes: {}),",
            value(&k.name)?,
            value(&k.learned_from)?,
            list(&k.units),
            list(&k.pm_nodes)
        )?;
    }
    writeln!(w, "        ],")?;
    writeln!(w, "    ),")?;
    writeln!(w, ")")
}

mod erased {
    /// Serialise any serde value to RON text.
    pub trait Ser {
        fn ron(&self, pretty: &ron::ser::PrettyConfig) -> std::io::Result<String>;
    }
    impl<T: serde::Serialize> Ser for T {
        fn ron(&self, pretty: &ron::ser::PrettyConfig) -> std::io::Result<String> {
            ron::ser::to_string_pretty(self, pretty.clone()).map_err(std::io::Error::other)
        }
    }
}

/// Read and check a save file.
pub fn load(path: &Path) -> Result<SaveFile, SaveError> {
    let file = path.display().to_string();
    let err = |location: String, message: String| SaveError {
        file: file.clone(),
        location,
        message,
    };
    let meta =
        std::fs::metadata(path).map_err(|e| err(String::new(), format!("cannot read: {e}")))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(err(
            String::new(),
            format!(
                "{} bytes is larger than any save ({MAX_FILE_BYTES} bytes at most)",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| err(String::new(), format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        err(
            String::new(),
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    parse(&file, &text)
}

/// Parse and check save-file text; `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<SaveFile, SaveError> {
    let err = |location: String, message: String| SaveError {
        file: file.to_string(),
        location,
        message,
    };
    // The version first, so that a newer or older file is refused for what it is.
    if let Some(version) = declared_version(text) {
        let at = locate(text, "format_version");
        if version > FORMAT_VERSION {
            return Err(err(
                at,
                format!(
                    "format_version {version} was written by a newer mimesis; this build reads format {FORMAT_VERSION}"
                ),
            ));
        }
        if version < OLDEST_VERSION {
            return Err(err(
                at,
                format!(
                    "format_version {version} is older than any format this build reads ({OLDEST_VERSION} to {FORMAT_VERSION}): the first save format is 1"
                ),
            ));
        }
    }
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let save: SaveFile = options.from_str(text).map_err(|e| {
        err(
            format!(":{}:{}", e.span.start.line, e.span.start.col),
            format!("{}", e.code),
        )
    })?;
    check(&save).map_err(|(place, message)| err(locate(text, &place), message))?;
    Ok(match save.format_version {
        1 => migrate_v2(migrate_v1(save)),
        2 => migrate_v2(save),
        _ => save,
    })
}

/// A version-2 file (one sequence per network) in today's format: one skill holding every unit, named
/// after the scene it was learned from (the scene file's name, else the scene's name, else `main`).
pub fn migrate_v2(mut s: SaveFile) -> SaveFile {
    let name = s
        .scene
        .as_ref()
        .map(|o| {
            std::path::Path::new(&o.path)
                .file_stem()
                .map(|f| f.to_string_lossy().into_owned())
                .filter(|f| !f.is_empty())
                .unwrap_or_else(|| o.name.clone())
        })
        .filter(|n| !n.trim().is_empty())
        .unwrap_or_else(|| crate::plan::MAIN_SKILL.to_string());
    let units: Vec<usize> = (0..s.cerebellum.units).collect();
    let pm_nodes = skill_nodes(&s.cerebellum, &units);
    s.cerebellum.skills = vec![SavedSkill {
        learned_from: name.clone(),
        name,
        units,
        pm_nodes,
    }];
    s.format_version = FORMAT_VERSION;
    s
}

/// The PM nodes a skill's units lead to (their `unit → node` links), sorted.
pub fn skill_nodes(c: &SavedCerebellum, units: &[usize]) -> Vec<usize> {
    let mut nodes: Vec<usize> = c
        .pm_up
        .iter()
        .filter(|l| units.contains(&l.from))
        .map(|l| l.to)
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

/// A version-1 file in format 2. Version 1 had one cerebellar unit per onset *index* and replayed
/// the chain from unit 0 when the drive started it; its units had no moments. Each unit's moment is
/// recovered from the learned chain: unit 0 at the start of the repetition, each next unit after the
/// delay its link `k → k+1` learned (`ln τ / ln d` ticks), so the migrated network replays the same
/// chain at the same delays. Every unit counts as seen once (all are replayed, as in version 1); the
/// links' spread, which version 1 did not keep, is 0.
pub fn migrate_v1(mut s: SaveFile) -> SaveFile {
    let c = &mut s.cerebellum;
    let decay = c.decay;
    let mut moments = vec![0.0; c.units];
    for k in 1..c.units {
        let delay = c
            .links
            .iter()
            .find(|l| l.from == k - 1 && l.to == k)
            .filter(|l| l.tau > 0.0 && l.tau < 1.0 && decay > 0.0 && decay < 1.0)
            .map(|l| l.tau.ln() / decay.ln())
            .unwrap_or(1.0);
        moments[k] = moments[k - 1] + delay;
    }
    c.moments = moments;
    c.seen = vec![1; c.units];
    s.format_version = 2;
    s
}

/// The `format_version` a document declares, if it can be read without parsing the rest.
fn declared_version(text: &str) -> Option<u32> {
    let k = text.find("format_version")?;
    let rest = text[k + "format_version".len()..]
        .trim_start()
        .strip_prefix(':')?
        .trim_start();
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}

/// `:line:column (place)` for a place named like `premotor.m1_up[3]`: the position of the section in
/// the text when it can be found.
fn locate(text: &str, place: &str) -> String {
    let mut key = place.split('.').next_back().unwrap_or(place).to_string();
    let mut index = None;
    if let Some((k, rest)) = key.clone().split_once('[') {
        key = k.to_string();
        index = rest.trim_end_matches(']').parse::<usize>().ok();
    }
    let section = if place.contains('.') {
        place.split('.').next().unwrap_or("")
    } else {
        ""
    };
    let start = if section.is_empty() {
        0
    } else {
        text.find(&format!("{section}:")).unwrap_or(0)
    };
    let mut at = text[start..].find(&format!("{key}:")).map(|k| start + k);
    if let (Some(a), Some(i)) = (at, index) {
        // the i-th entry after the key: count opening parentheses of entries
        let body = &text[a..];
        if let Some(open) = body.find('[') {
            let mut depth = 0;
            let mut seen = 0;
            for (off, ch) in body[open + 1..].char_indices() {
                match ch {
                    '(' if depth == 0 => {
                        if seen == i {
                            at = Some(a + open + 1 + off);
                            break;
                        }
                        seen += 1;
                        depth += 1;
                    }
                    '(' => depth += 1,
                    ')' => depth -= 1,
                    ']' if depth == 0 => break,
                    _ => {}
                }
            }
        }
    }
    match at {
        Some(offset) => {
            let line = text[..offset].matches('\n').count() + 1;
            let col = offset - text[..offset].rfind('\n').map(|k| k + 1).unwrap_or(0) + 1;
            format!(":{line}:{col} ({place})")
        }
        None => format!(":1:1 ({place})"),
    }
}

type Problem = (String, String);

/// A network's saved decay or floor is what its parameters make it (the networks are rebuilt from the
/// parameters, whose ranges [`Params::validate`] checks, so a value that disagrees would be silently
/// reinterpreted).
fn agrees(place: &str, saved: f64, source: &str, implied: f64) -> Result<(), Problem> {
    if saved.to_bits() == implied.to_bits() || saved == implied {
        Ok(())
    } else {
        Err((
            place.into(),
            format!("{saved} disagrees with {source} ({implied})"),
        ))
    }
}

fn check_links(
    place: &str,
    list: &[SavedLink],
    from_n: usize,
    to_n: usize,
    same: bool,
) -> Result<(), Problem> {
    for (k, l) in list.iter().enumerate() {
        let at = || format!("{place}[{k}]");
        if k > 0 && (list[k - 1].from, list[k - 1].to) >= (l.from, l.to) {
            return Err((
                at(),
                "links must be sorted by `from` then `to`, each pair once".into(),
            ));
        }
        if l.from >= from_n {
            return Err((
                at(),
                format!("from = {} is not a unit (expected < {from_n})", l.from),
            ));
        }
        if l.to >= to_n {
            return Err((
                at(),
                format!("to = {} is not a unit (expected < {to_n})", l.to),
            ));
        }
        if same && l.from == l.to {
            return Err((
                at(),
                "a unit cannot link to itself (its decay is its self-connection)".into(),
            ));
        }
        if !(l.tau.is_finite() && l.tau > 0.0) {
            return Err((at(), format!("tau = {} must be finite and > 0", l.tau)));
        }
        if !(l.weight.is_finite() && l.weight > 0.0) {
            return Err((
                at(),
                format!("weight = {} must be finite and > 0", l.weight),
            ));
        }
    }
    Ok(())
}

/// A format-3 repertoire: named skills (unique, 1 to [`crate::plan::MAX_SKILL_NAME`] characters),
/// every cerebellar unit in exactly one, node indices within PM.
fn check_skills(c: &SavedCerebellum, pm_units: usize) -> Result<(), Problem> {
    let mut owner = vec![None::<usize>; c.units];
    for (k, skill) in c.skills.iter().enumerate() {
        let at = |field: &str| format!("cerebellum.skills[{k}]{field}");
        if skill.name.trim().is_empty() || skill.name.chars().count() > crate::plan::MAX_SKILL_NAME
        {
            return Err((
                at(".name"),
                format!(
                    "a skill's name has 1 to {} characters",
                    crate::plan::MAX_SKILL_NAME
                ),
            ));
        }
        if c.skills[..k].iter().any(|o| o.name == skill.name) {
            return Err((
                at(".name"),
                format!("two skills are named `{}`", skill.name),
            ));
        }
        for &u in &skill.units {
            match owner.get_mut(u) {
                None => {
                    return Err((
                        at(".units"),
                        format!("unit {u} is not a unit (expected < {})", c.units),
                    ));
                }
                Some(Some(other)) => {
                    return Err((at(".units"), format!("unit {u} is already skill {other}'s")));
                }
                Some(slot) => *slot = Some(k),
            }
        }
        if let Some(n) = skill.pm_nodes.iter().find(|&&n| n >= pm_units) {
            return Err((
                at(".pm_nodes"),
                format!("node {n} is not a PM node (expected < {pm_units})"),
            ));
        }
    }
    if let Some(u) = owner.iter().position(|o| o.is_none()) {
        return Err((
            "cerebellum.skills".into(),
            format!("unit {u} belongs to no skill"),
        ));
    }
    Ok(())
}

/// Everything a loaded file must satisfy before it is built into networks.
pub fn check(s: &SaveFile) -> Result<(), Problem> {
    if s.skeleton != SKELETON_ID {
        return Err((
            "skeleton".into(),
            format!(
                "this network was learned by skeleton `{}`; this build's is `{SKELETON_ID}`",
                s.skeleton
            ),
        ));
    }
    s.parameters
        .validate()
        .map_err(|e| ("parameters".to_string(), e.to_string()))?;
    let p = &s.premotor;
    if p.units > premotor::CAPACITY {
        return Err((
            "premotor.units".into(),
            format!("{} units; PM holds at most {}", p.units, premotor::CAPACITY),
        ));
    }
    if p.units < PRIMITIVES.len() {
        return Err((
            "premotor.units".into(),
            format!(
                "{} units; PM has at least its {} innate nodes",
                p.units,
                PRIMITIVES.len()
            ),
        ));
    }
    if p.nodes.len() != p.units {
        return Err((
            "premotor.nodes".into(),
            format!("{} nodes listed for {} units", p.nodes.len(), p.units),
        ));
    }
    for (k, n) in p.nodes.iter().enumerate() {
        let expected = PRIMITIVES
            .get(k)
            .map(|p| SavedNode::Innate(p.to_string()))
            .unwrap_or(SavedNode::Learned);
        if *n != expected {
            return Err((
                format!("premotor.nodes[{k}]"),
                format!("expected {expected:?}, found {n:?}"),
            ));
        }
    }
    let implied = s.parameters.premotor();
    agrees(
        "premotor.decay",
        p.decay,
        "parameters.premotor_decay",
        implied.decay,
    )?;
    agrees("premotor.floor", p.floor, "PM's floor", implied.floor)?;
    check_links("premotor.links", &p.links, p.units, p.units, true)?;
    check_links("premotor.m1_up", &p.m1_up, M1_CELLS, p.units, false)?;
    check_links("premotor.m1_down", &p.m1_down, p.units, M1_CELLS, false)?;
    check_links(
        "premotor.triggers",
        &p.triggers,
        p.units,
        PRIMITIVES.len(),
        false,
    )?;
    let c = &s.cerebellum;
    if c.units > cerebellum::CAPACITY {
        return Err((
            "cerebellum.units".into(),
            format!(
                "{} units; the cerebellum holds at most {}",
                c.units,
                cerebellum::CAPACITY
            ),
        ));
    }
    let implied = s.parameters.cerebellum();
    agrees(
        "cerebellum.decay",
        c.decay,
        "parameters.cerebellum_decay",
        implied.decay,
    )?;
    agrees(
        "cerebellum.floor",
        c.floor,
        "parameters.cerebellum_floor",
        implied.floor,
    )?;
    check_links("cerebellum.links", &c.links, c.units, c.units, true)?;
    check_links("cerebellum.pm_up", &c.pm_up, c.units, p.units, false)?;
    check_links("cerebellum.pm_down", &c.pm_down, p.units, c.units, false)?;
    if s.format_version >= 2 {
        if c.moments.len() != c.units {
            return Err((
                "cerebellum.moments".into(),
                format!("{} moments listed for {} units", c.moments.len(), c.units),
            ));
        }
        if let Some(k) = c
            .moments
            .iter()
            .position(|m| !m.is_finite() || *m < -1e9 || *m > 1e9)
        {
            return Err((
                "cerebellum.moments".into(),
                format!(
                    "moment {k} = {} is not a tick of a repetition",
                    c.moments[k]
                ),
            ));
        }
        if c.seen.len() != c.units {
            return Err((
                "cerebellum.seen".into(),
                format!("{} sightings listed for {} units", c.seen.len(), c.units),
            ));
        }
    }
    if s.format_version >= 3 {
        check_skills(c, p.units)?;
    }
    for (place, list) in [
        ("premotor.links", &p.links),
        ("premotor.m1_up", &p.m1_up),
        ("premotor.m1_down", &p.m1_down),
        ("premotor.triggers", &p.triggers),
        ("cerebellum.links", &c.links),
        ("cerebellum.pm_up", &c.pm_up),
        ("cerebellum.pm_down", &c.pm_down),
    ] {
        if let Some(k) = list
            .iter()
            .position(|l| !(l.spread.is_finite() && l.spread >= 0.0))
        {
            return Err((
                format!("{place}[{k}]"),
                format!("spread = {} must be finite and ≥ 0", list[k].spread),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_are_read_first() {
        assert_eq!(declared_version("(\n format_version: 7,"), Some(7));
        let e = parse("f.ron", "(format_version: 9, skeleton: \"x\")").unwrap_err();
        assert!(e.message.contains("newer"), "{e}");
        let e = parse("f.ron", "(format_version: 0)").unwrap_err();
        assert!(e.message.contains("older"), "{e}");
    }

    fn valid_text() -> String {
        let mut f = largest_network();
        f.premotor.units = 14;
        f.premotor.nodes.truncate(14);
        f.premotor.links = vec![SavedLink {
            from: 12,
            to: 13,
            tau: 0.3,
            weight: 2.0,
            spread: 0.0,
        }];
        f.premotor.m1_up = vec![
            SavedLink {
                from: 4,
                to: 12,
                tau: 0.4,
                weight: 3.0,
                spread: 0.0,
            },
            SavedLink {
                from: 9,
                to: 13,
                tau: 0.2,
                weight: 1.0,
                spread: 0.0,
            },
        ];
        f.premotor.m1_down = vec![SavedLink {
            from: 12,
            to: 4,
            tau: 2.5,
            weight: 3.0,
            spread: 0.0,
        }];
        f.premotor.triggers = vec![SavedLink {
            from: 0,
            to: 0,
            tau: 1.0,
            weight: 1.0,
            spread: 0.0,
        }];
        f.cerebellum.units = 2;
        f.cerebellum.moments = vec![0.0, 65.0];
        f.cerebellum.seen = vec![3, 3];
        f.cerebellum.links = vec![SavedLink {
            from: 0,
            to: 1,
            tau: 0.02,
            weight: 3.0,
            spread: 0.0,
        }];
        f.cerebellum.pm_up = vec![SavedLink {
            from: 0,
            to: 12,
            tau: 0.24,
            weight: 3.0,
            spread: 0.0,
        }];
        f.cerebellum.pm_down = vec![SavedLink {
            from: 12,
            to: 0,
            tau: 4.1,
            weight: 3.0,
            spread: 0.0,
        }];
        f.cerebellum.skills = vec![
            SavedSkill {
                name: "wave".into(),
                learned_from: "s".into(),
                units: vec![0],
                pm_nodes: vec![12],
            },
            SavedSkill {
                name: "reach".into(),
                learned_from: "s".into(),
                units: vec![1],
                pm_nodes: vec![],
            },
        ];
        f.scene = Some(SceneOrigin {
            name: "s".into(),
            path: "scenes/s.ron".into(),
            seed: 4,
            text: "(\"quoted\")\n".into(),
        });
        let mut out = Vec::new();
        write_ron(&mut out, &f).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn a_written_file_reads_back_identically() {
        let text = valid_text();
        let f = parse("f.ron", &text).unwrap();
        let mut again = Vec::new();
        write_ron(&mut again, &f).unwrap();
        assert_eq!(String::from_utf8(again).unwrap(), text);
        let r = restore(&f);
        assert_eq!(r.premotor.m1.up.get(4, 12).unwrap().tau, 0.4);
        assert_eq!(r.cerebellum_connections.get(0, 1).unwrap().weight, 3.0);
    }

    #[test]
    fn a_version_1_file_is_migrated_with_its_chain_timing() {
        // version 1 had no moments, sightings or spreads
        let text = valid_text()
            .replace("format_version: 3", "format_version: 1")
            .replace(", spread: 0.0", "");
        let i = text.find("        moments:").unwrap();
        let j = text[i..].find("    ),").unwrap();
        let v1 = format!("{}{}", &text[..i], &text[i + j..]);
        let f = parse("f.ron", &v1).unwrap();
        assert_eq!(f.format_version, FORMAT_VERSION);
        // unit 1 follows unit 0 after the delay its link learned: τ = d^Δ
        let d = f.cerebellum.decay;
        assert_eq!(f.cerebellum.moments[0], 0.0);
        assert!((f.cerebellum.moments[1] - 0.02f64.ln() / d.ln()).abs() < 1e-9);
        assert_eq!(f.cerebellum.seen, vec![1, 1]);
        // and, as every file before format 3, it is one skill named after its scene
        assert_eq!(f.cerebellum.skills.len(), 1);
        assert_eq!(f.cerebellum.skills[0].name, "s");
        assert_eq!(f.cerebellum.skills[0].units, vec![0, 1]);
        assert_eq!(f.cerebellum.skills[0].pm_nodes, vec![12]);
        // a version-2 file must list its moments
        let e = parse(
            "f.ron",
            &valid_text().replace("moments: [0.0, 65.0]", "moments: [0.0]"),
        )
        .unwrap_err();
        assert!(e.message.contains("1 moments listed for 2 units"), "{e}");
    }

    #[test]
    fn semantic_errors_are_located() {
        let text = valid_text().replace("(from: 9, to: 13,", "(from: 9, to: 99,");
        let e = parse("f.ron", &text).unwrap_err();
        assert!(
            e.to_string().starts_with("f.ron:") && e.to_string().contains("premotor.m1_up[1]"),
            "{e}"
        );
        assert!(e.message.contains("expected < 14"), "{e}");
        let line = text.lines().position(|l| l.contains("to: 99")).unwrap() + 1;
        assert!(
            e.location.starts_with(&format!(":{line}:")),
            "{e} (line {line})"
        );
        let e = parse(
            "f.ron",
            &valid_text().replace("units: 14", "units: 100000000"),
        )
        .unwrap_err();
        assert!(e.message.contains("at most 4096"), "{e}");
        let e = parse("f.ron", &valid_text().replace("tau: 0.3,", "tau: -0.3,")).unwrap_err();
        assert!(e.message.contains("tau = -0.3"), "{e}");
        let e = parse(
            "f.ron",
            &valid_text().replace("epsilon: 0.1", "epsilon: -1.0"),
        )
        .unwrap_err();
        assert!(e.message.contains("epsilon"), "{e}");
    }

    #[test]
    fn a_repertoire_is_checked_and_older_files_are_one_skill() {
        let text = valid_text();
        let f = parse("f.ron", &text).unwrap();
        let r = restore(&f);
        assert_eq!(r.cerebellum.skill_of, vec![0, 1]);
        assert_eq!(r.cerebellum.skills[1].name, "reach");
        for (from, to, why) in [
            (
                "name: \"reach\"",
                "name: \"wave\"",
                "two skills are named `wave`",
            ),
            ("units: [1]", "units: [0]", "unit 0 is already skill 0's"),
            ("units: [1]", "units: []", "unit 1 belongs to no skill"),
            ("units: [1]", "units: [5]", "unit 5 is not a unit"),
            ("name: \"reach\"", "name: \"\"", "1 to 64 characters"),
            (
                "pm_nodes: [12]",
                "pm_nodes: [99]",
                "node 99 is not a PM node",
            ),
        ] {
            let e = parse("f.ron", &text.replace(from, to)).unwrap_err();
            assert!(
                e.message.contains(why) && e.location.contains("cerebellum.skills"),
                "{to}: {e}"
            );
        }
        // a version-2 file holds one sequence: one skill named after its scene file
        let i = text.find("        skills:").unwrap();
        let j = text[i..].find("    ),").unwrap();
        let v2 = format!("{}{}", &text[..i], &text[i + j..])
            .replace("format_version: 3", "format_version: 2");
        let f = parse("f.ron", &v2).unwrap();
        assert_eq!(f.format_version, FORMAT_VERSION);
        assert_eq!(f.cerebellum.skills.len(), 1);
        assert_eq!(
            (
                f.cerebellum.skills[0].name.as_str(),
                f.cerebellum.skills[0].units.as_slice()
            ),
            ("s", [0usize, 1].as_slice())
        );
    }

    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let e = parse("g.ron", &text).unwrap_err();
            prop_assert!(e.to_string().starts_with("g.ron:"), "{}", e);
        }

        #[test]
        fn truncations_are_refused_with_a_position(cut in 0usize..4000) {
            let text = valid_text();
            let cut = cut.min(text.len() - 2); // at least the closing parenthesis is cut
            if let Some(prefix) = text.get(..cut) {
                let e = parse("t.ron", prefix).unwrap_err();
                let shown = e.to_string();
                prop_assert!(shown.starts_with("t.ron:") && shown[6..].chars().next().is_some_and(|c| c.is_ascii_digit()), "{}", shown);
            }
        }

        #[test]
        fn mutations_never_panic(pos in 0usize..4000, byte in any::<u8>(), delete in any::<bool>()) {
            let mut bytes = valid_text().into_bytes();
            let pos = pos % bytes.len();
            if delete { bytes.remove(pos); } else { bytes[pos] = byte; }
            let text = String::from_utf8_lossy(&bytes);
            match parse("m.ron", &text) {
                Ok(f) => { prop_assert!(check(&f).is_ok()); let _ = restore(&f); }
                Err(e) => prop_assert!(e.to_string().starts_with("m.ron:"), "{}", e),
            }
        }
    }

    #[test]
    fn places_are_located() {
        let text = "(\n    premotor: (\n        m1_up: [\n            (from: 1),\n            (from: 2),\n        ],\n    ),\n)";
        assert_eq!(
            locate(text, "premotor.m1_up[1]"),
            ":5:13 (premotor.m1_up[1])"
        );
        assert_eq!(locate(text, "premotor.m1_up"), ":3:9 (premotor.m1_up)");
    }
}
