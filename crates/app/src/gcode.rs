//! G-code programs followed by the tool point.
//!
//! The `gcode` crate reads the syntax (words, comments, line numbers, where
//! each word is); the modal interpreter here turns the blocks into moves:
//!
//! * G0 rapid (at [`GcodeOptions::rapid_speed`]), G1 feed, G2/G3 arcs
//!   (clockwise / counter-clockwise seen from the plane's normal) with I/J/K
//!   centre offsets from the start or an R radius (negative: more than half a
//!   turn; full circles with I/J/K), helical when the third axis moves;
//! * G17/G18/G19 arc planes (XY, ZX, YZ), G20/G21 inches/millimetres (default
//!   millimetres), G90/G91 absolute/relative (default absolute), G92 set
//!   position, G4 dwell (P seconds, as LinuxCNC and Grbl read it), F feed
//!   rate (units per minute, modal), M2/M30 end;
//! * skipped with a warning (harmless for the path): spindle and coolant
//!   M3/M4/M5/M7/M8/M9, S, T, M6, and G40, G49, G54, G61, G64, G80, G94;
//! * any other code, a variable (`#1`), a word given twice, or an arc whose
//!   end is not on its circle: an error naming the line, column and block.
//!
//! Numbers are read again from the source text in double precision (the
//! `gcode` crate keeps f32). The program's zero is placed at
//! [`GcodeOptions::origin`] in the arm's base frame, its axes mapped by
//! [`Plane`]. Arcs are split into chords no farther than
//! [`GcodeOptions::tolerance`] from the circle; timing follows the feed
//! rates (constant speed along each move), slowed where per-joint velocity
//! or acceleration limits are given and the joints cannot follow. Every sample and
//! every animation frame is solved with IK, each reached continuously from
//! the previous one, before anything is written.

use std::fmt;
use std::str::FromStr;

use rprkin_kin::nalgebra::{Point3, Vector3};
use rprkin_kin::{KinError, Profile, path_trajectory};

use crate::error::{AppError, Result};
use crate::plan::{MAX_FPS, MAX_SAMPLES, MIN_FPS, Motion, PathKind, Plan};
use crate::robot::Robot;

/// How the program's X, Y, Z map onto the arm's base frame (right-handed either way).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    /// X, Y, Z as x, y, z: drawing on a table.
    #[default]
    Xy,
    /// X, Y, Z as x, z, −y: drawing on a wall facing −y (program Y up).
    Xz,
    /// X, Y, Z as y, z, x: drawing on a wall facing +x (program Y up).
    Yz,
}

impl Plane {
    /// The names [`FromStr`] accepts.
    pub const NAMES: [&'static str; 3] = ["xy", "xz", "yz"];

    /// The plane's name.
    pub fn name(self) -> &'static str {
        match self {
            Plane::Xy => "xy",
            Plane::Xz => "xz",
            Plane::Yz => "yz",
        }
    }

    /// A program vector in the base frame.
    pub fn to_world(self, v: Vector3<f64>) -> Vector3<f64> {
        match self {
            Plane::Xy => v,
            Plane::Xz => Vector3::new(v.x, -v.z, v.y),
            Plane::Yz => Vector3::new(v.z, v.x, v.y),
        }
    }
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Plane {
    type Err = KinError;

    fn from_str(s: &str) -> std::result::Result<Self, KinError> {
        rprkin_kin::parse_choice("plane", s, &[Plane::Xy, Plane::Xz, Plane::Yz], Plane::name)
    }
}

/// Default largest distance of the sampled path from the programmed one, metres (0.1 mm).
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// Default speed of G0 rapid moves, metres per second.
pub const DEFAULT_RAPID_SPEED: f64 = 0.1;

/// Where and how a program runs.
#[derive(Debug, Clone, PartialEq)]
pub struct GcodeOptions {
    /// Where the program's zero is, metres in the arm's base frame (see [`default_origin`]).
    pub origin: [f64; 3],
    /// How the program's axes map onto the base frame.
    pub plane: Plane,
    /// Largest distance of the sampled path from the programmed one, metres.
    pub tolerance: f64,
    /// Speed of G0 moves, metres per second.
    pub rapid_speed: f64,
    /// The tool pitch held along the path, radians (arms with a tool pitch; default 0).
    pub pitch: Option<f64>,
    /// Animation frames per second.
    pub fps: f64,
    /// Per-joint velocity limits, rad/s or m/s: where the feed asks more of a
    /// joint, the tool slows down there. `None`: the feed alone.
    pub max_velocity: Option<Vec<f64>>,
    /// Per-joint acceleration limits, rad/s² or m/s²: where joint rates change
    /// (and from rest at the start, to rest at the end) the motion is
    /// stretched until no joint's rate changes faster. `None`: the feed alone
    /// (speed changes at once).
    pub max_acceleration: Option<Vec<f64>>,
}

impl GcodeOptions {
    /// Defaults for `robot`: its [`default_origin`], the XY plane, 0.1 mm,
    /// 0.1 m/s rapids, pitch 0 where the arm has one, 30 frames/s.
    pub fn for_robot(robot: &Robot) -> Self {
        GcodeOptions {
            origin: default_origin(robot),
            plane: Plane::Xy,
            tolerance: DEFAULT_TOLERANCE,
            rapid_speed: DEFAULT_RAPID_SPEED,
            pitch: robot.model().has_tool_pitch().then_some(0.0),
            fps: crate::plan::DEFAULT_FPS,
            max_velocity: None,
            max_acceleration: None,
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |option: &'static str, value: f64, allowed: &str| AppError::InvalidOption {
            option,
            value: value.to_string(),
            allowed: allowed.into(),
        };
        if let Some(v) = self.origin.iter().find(|v| !v.is_finite()) {
            return Err(bad("origin", *v, "finite metres"));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 1e-7 && self.tolerance <= 0.1) {
            return Err(bad("tolerance", self.tolerance, "1e-7 to 0.1 m"));
        }
        if !(self.rapid_speed.is_finite() && self.rapid_speed > 0.0 && self.rapid_speed <= 100.0) {
            return Err(bad("rapid speed", self.rapid_speed, "0 to 100 m/s"));
        }
        if !(self.fps.is_finite() && self.fps >= MIN_FPS && self.fps <= MAX_FPS) {
            return Err(bad("fps", self.fps, &format!("{MIN_FPS} to {MAX_FPS}")));
        }
        if let Some(p) = self.pitch.filter(|p| !p.is_finite()) {
            return Err(bad("pitch", p, "a finite angle"));
        }
        Ok(())
    }
}

/// Where a program's zero goes when no origin is given: the start point of
/// the built-in arms' demo (RPR (1.5, 0, 1.5) m, four-joint arm (0.35, 0,
/// 0.25) m), else the tool point with every joint at the middle of its limits.
pub fn default_origin(robot: &Robot) -> [f64; 3] {
    match robot.default_motion() {
        Some(Motion::Inverse { from, .. }) => *from,
        _ => {
            let arm = robot.model();
            let p = arm.fk_point_unchecked(&arm.mid_configuration());
            [p.x, p.y, p.z]
        }
    }
}

/// A block of the program, as the errors and the summary name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockRef {
    /// Line, from 1.
    pub line: usize,
    /// Column of the word, from 1 (characters).
    pub column: usize,
    /// The line's text, trimmed.
    pub text: String,
}

/// What a move is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MoveKind {
    /// G0.
    Rapid,
    /// G1.
    Feed,
    /// G2 or G3.
    Arc,
    /// G4.
    Dwell,
}

/// One move of the interpreted program in the machine frame (metres): where
/// the tool goes, from its position at the program's start (G92 shifts the
/// coordinates the program writes, not the machine).
#[derive(Debug, Clone, PartialEq)]
pub struct Move {
    /// What it is.
    pub kind: MoveKind,
    /// Points along it, the start first and the end last (arcs: chords within the tolerance).
    pub points: Vec<Point3<f64>>,
    /// How long it takes, seconds.
    pub duration: f64,
    /// Its length, metres (arcs: along the arc).
    pub length: f64,
    /// Index into [`Program::blocks`].
    pub block: usize,
}

/// An interpreted program: its moves, the blocks they came from, and the
/// codes skipped with a warning.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// The moves, in order.
    pub moves: Vec<Move>,
    /// The blocks that moved (or dwelt).
    pub blocks: Vec<BlockRef>,
    /// Harmless codes skipped, once each (`line 3: M3 (spindle) skipped`).
    pub warnings: Vec<String>,
    /// Blocks read (up to M2/M30 or the end).
    pub block_count: usize,
}

impl Program {
    /// Total length of the moves, metres.
    pub fn length(&self) -> f64 {
        self.moves.iter().map(|m| m.length).sum()
    }

    /// Total time, seconds.
    pub fn duration(&self) -> f64 {
        self.moves.iter().map(|m| m.duration).sum()
    }
}

/// The error for `source` at `span`.
struct Located<'a> {
    file: &'a str,
    src: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> Located<'a> {
    fn new(file: &'a str, src: &'a str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Located {
            file,
            src,
            line_starts,
        }
    }

    /// The block at byte `at` (line, column, text).
    fn block(&self, at: usize) -> BlockRef {
        let at = at.min(self.src.len());
        let line = self.line_starts.partition_point(|s| *s <= at).max(1) - 1;
        let start = self.line_starts[line];
        let end = self
            .line_starts
            .get(line + 1)
            .map_or(self.src.len(), |e| e - 1);
        let text = self.src.get(start..end).unwrap_or("").trim();
        let column = self.src.get(start..at).map_or(1, |s| s.chars().count() + 1);
        BlockRef {
            line: line + 1,
            column,
            text: rprkin_kin::brief(text),
        }
    }

    fn error(&self, at: usize, message: impl Into<String>) -> AppError {
        gcode_error(self.file, self.block(at), message.into(), None)
    }
}

fn gcode_error(file: &str, b: BlockRef, message: String, source: Option<KinError>) -> AppError {
    AppError::Gcode {
        file: file.to_owned(),
        line: b.line,
        column: b.column,
        block: b.text,
        message,
        source: source.map(Box::new),
    }
}

/// The arc plane (G17/G18/G19): the two in-plane axes and the normal, as indices into x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ArcPlane {
    G17,
    G18,
    G19,
}

impl ArcPlane {
    /// (u, v, normal) with u × v = normal.
    fn axes(self) -> (usize, usize, usize) {
        match self {
            ArcPlane::G17 => (0, 1, 2),
            ArcPlane::G18 => (2, 0, 1),
            ArcPlane::G19 => (1, 2, 0),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion4 {
    Rapid,
    Feed,
    Cw,
    Ccw,
}

/// A word of a block: its letter, value and where it is.
#[derive(Debug, Clone, Copy)]
struct Word {
    letter: char,
    value: f64,
    at: usize,
}

/// The modal state.
struct State {
    /// Metres per program unit.
    unit: f64,
    absolute: bool,
    plane: ArcPlane,
    /// Metres per second.
    feed: Option<f64>,
    motion: Option<Motion4>,
    /// Machine position, metres, program frame.
    pos: Vector3<f64>,
    /// G92: program coordinate = machine − offset.
    offset: Vector3<f64>,
}

/// The value of an argument, read again from the source in double precision.
fn word_value(
    src: &str,
    letter: char,
    value: &gcode::Value,
    span: gcode::core::Span,
) -> Option<f64> {
    match value {
        gcode::Value::Literal(l) => {
            let text = src.get(span.start..span.end()).unwrap_or("");
            let text = text
                .trim_start()
                .strip_prefix(letter)
                .or_else(|| text.trim_start().strip_prefix(letter.to_ascii_lowercase()));
            let parsed = text.and_then(|t| t.trim().parse::<f64>().ok());
            Some(parsed.unwrap_or(f64::from(*l)))
        }
        _ => None,
    }
}

/// Codes skipped with a warning: they do not move the tool.
fn harmless(letter: char, major: u32, minor: u32) -> Option<&'static str> {
    match (letter, major, minor) {
        ('M', 3 | 4, 0) => Some("spindle on"),
        ('M', 5, 0) => Some("spindle off"),
        ('M', 6, 0) => Some("tool change"),
        ('M', 7 | 8, 0) => Some("coolant on"),
        ('M', 9, 0) => Some("coolant off"),
        ('G', 40, 0) => Some("cutter compensation off"),
        ('G', 49, 0) => Some("tool length offset off"),
        ('G', 54, 0) => Some("work offset 1: coordinates are used as given"),
        ('G', 61 | 64, 0) => Some("path blending mode"),
        ('G', 80, 0) => Some("canned cycle off"),
        ('G', 94, 0) => Some("feed per minute, as assumed"),
        _ => None,
    }
}

/// Interprets `src` (the text of the file named `file`, for messages).
///
/// # Errors
/// [`AppError::Gcode`] naming the line, column and block: a malformed word,
/// an unsupported code, a variable, a word given twice, a feed move before
/// any F, an arc whose end is off its circle or whose radius is too small;
/// [`AppError::InvalidOption`] for bad options.
pub fn interpret(src: &str, file: &str, opts: &GcodeOptions) -> Result<Program> {
    opts.validate()?;
    let loc = Located::new(file, src);
    let parsed = gcode::parse(src).map_err(|d| {
        let first = d.iter().next();
        let at = first.map_or(0, |d| d.span.start);
        let what = first.map_or("malformed G-code".to_owned(), |d| d.kind.to_string());
        loc.error(at, format!("malformed word: {what}"))
    })?;
    let mut st = State {
        unit: 1e-3,
        absolute: true,
        plane: ArcPlane::G17,
        feed: None,
        motion: None,
        pos: Vector3::zeros(),
        offset: Vector3::zeros(),
    };
    let mut program = Program {
        moves: Vec::new(),
        blocks: Vec::new(),
        warnings: Vec::new(),
        block_count: 0,
    };
    let mut warned: Vec<String> = Vec::new();
    for block in &parsed.blocks {
        if block.codes.is_empty() && block.word_addresses.is_empty() {
            continue;
        }
        program.block_count += 1;
        let mut codes: Vec<(char, u32, u32, usize)> = Vec::new();
        let mut words: Vec<Word> = Vec::new();
        let mut add_word = |letter: char,
                            value: &gcode::Value,
                            span: gcode::core::Span|
         -> Result<()> {
            let letter = letter.to_ascii_uppercase();
            let v = word_value(src, letter, value, span).ok_or_else(|| {
                loc.error(
                    span.start,
                    format!("{letter}{value}: variables are not supported"),
                )
            })?;
            if !v.is_finite() {
                return Err(loc.error(span.start, format!("{letter}: {v} is not a finite number")));
            }
            if words.iter().any(|w| w.letter == letter) {
                return Err(loc.error(span.start, format!("{letter} is given twice in one block")));
            }
            words.push(Word {
                letter,
                value: v,
                at: span.start,
            });
            Ok(())
        };
        for code in &block.codes {
            let (letter, number, span, args) = match code {
                gcode::Code::General(g) => ('G', g.number, g.span, &g.args),
                gcode::Code::Miscellaneous(m) => ('M', m.number, m.span, &m.args),
                gcode::Code::ToolChange(t) => ('T', t.number, t.span, &t.args),
                _ => return Err(loc.error(block.span.start, "an unknown kind of code")),
            };
            let minor = number.minor().map_or(0, |m| m.get());
            codes.push((letter, number.major(), minor, span.start));
            for a in args {
                add_word(a.letter, &a.value, a.span)?;
            }
        }
        for w in &block.word_addresses {
            add_word(w.letter, &w.value, w.span)?;
        }
        let mut dwell = false;
        let mut set_position = false;
        let mut end = false;
        for &(letter, major, minor, at) in &codes {
            let b = loc.block(at);
            match (letter, major, minor) {
                ('G', 0, 0) => st.motion = Some(Motion4::Rapid),
                ('G', 1, 0) => st.motion = Some(Motion4::Feed),
                ('G', 2, 0) => st.motion = Some(Motion4::Cw),
                ('G', 3, 0) => st.motion = Some(Motion4::Ccw),
                ('G', 4, 0) => dwell = true,
                ('G', 17, 0) => st.plane = ArcPlane::G17,
                ('G', 18, 0) => st.plane = ArcPlane::G18,
                ('G', 19, 0) => st.plane = ArcPlane::G19,
                ('G', 20, 0) => st.unit = 0.0254,
                ('G', 21, 0) => st.unit = 1e-3,
                ('G', 90, 0) => st.absolute = true,
                ('G', 91, 0) => st.absolute = false,
                ('G', 92, 0) => set_position = true,
                ('M', 2 | 30, 0) => end = true,
                ('M', 0 | 1, 0) => {}
                ('T', ..) => warn_once(&mut warned, &b, "T (tool select) skipped".into()),
                _ => match harmless(letter, major, minor) {
                    Some(what) => warn_once(
                        &mut warned,
                        &b,
                        format!("{} ({what}) skipped", code_name(letter, major, minor)),
                    ),
                    None => {
                        return Err(loc.error(
                            at,
                            format!("{} is not supported", code_name(letter, major, minor)),
                        ));
                    }
                },
            }
        }
        let word = |c: char| words.iter().find(|w| w.letter == c).copied();
        for w in &words {
            match w.letter {
                'X' | 'Y' | 'Z' | 'I' | 'J' | 'K' | 'R' | 'F' | 'P' => {}
                'S' => warn_once(
                    &mut warned,
                    &loc.block(w.at),
                    "S (spindle speed) skipped".into(),
                ),
                'N' | 'O' => {}
                other => {
                    return Err(loc.error(w.at, format!("{other} is not a word rprkin reads")));
                }
            }
        }
        if let Some(f) = word('F') {
            if f.value <= 0.0 {
                return Err(loc.error(f.at, format!("F{} must be a positive feed rate", f.value)));
            }
            st.feed = Some(f.value * st.unit / 60.0);
        }
        let at = block.span.start;
        if set_position {
            for (k, c) in ['X', 'Y', 'Z'].into_iter().enumerate() {
                if let Some(w) = word(c) {
                    st.offset[k] = st.pos[k] - w.value * st.unit;
                }
            }
        } else if dwell {
            let p = word('P').ok_or_else(|| loc.error(at, "G4 needs P, the dwell in seconds"))?;
            if p.value < 0.0 {
                return Err(loc.error(p.at, format!("G4 P{}: a dwell cannot be negative", p.value)));
            }
            let here = Point3::from(st.pos);
            program.blocks.push(loc.block(at));
            program.moves.push(Move {
                kind: MoveKind::Dwell,
                points: vec![here, here],
                duration: p.value,
                length: 0.0,
                block: program.blocks.len() - 1,
            });
        } else if ['X', 'Y', 'Z'].iter().any(|c| word(*c).is_some()) {
            let motion = st.motion.ok_or_else(|| {
                loc.error(
                    at,
                    "coordinates without a motion: give G0, G1, G2 or G3 first",
                )
            })?;
            let mut target = st.pos;
            for (k, c) in ['X', 'Y', 'Z'].into_iter().enumerate() {
                if let Some(w) = word(c) {
                    target[k] = if st.absolute {
                        w.value * st.unit + st.offset[k]
                    } else {
                        st.pos[k] + w.value * st.unit
                    };
                }
            }
            let b = loc.block(at);
            let block_index = program.blocks.len();
            let mv = make_move(&st, motion, target, &word, opts, block_index, |m| {
                gcode_error(file, b.clone(), m, None)
            })?;
            program.blocks.push(b);
            program.moves.push(mv);
            st.pos = target;
        }
        if end {
            break;
        }
    }
    program.warnings = warned;
    Ok(program)
}

fn code_name(letter: char, major: u32, minor: u32) -> String {
    if minor == 0 {
        format!("{letter}{major}")
    } else {
        format!("{letter}{major}.{minor}")
    }
}

fn warn_once(warned: &mut Vec<String>, b: &BlockRef, what: String) {
    if !warned.iter().any(|w| w.ends_with(&what)) {
        warned.push(format!("line {}: {what}", b.line));
    }
}

/// The move of block `block` from `st.pos` to `target` (machine frame).
fn make_move(
    st: &State,
    motion: Motion4,
    target: Vector3<f64>,
    word: &dyn Fn(char) -> Option<Word>,
    opts: &GcodeOptions,
    block: usize,
    err: impl Fn(String) -> AppError,
) -> Result<Move> {
    let start = st.pos;
    let speed = match motion {
        Motion4::Rapid => opts.rapid_speed,
        _ => st.feed.ok_or_else(|| {
            err("no feed rate: give F (units per minute) before the first G1, G2 or G3".into())
        })?,
    };
    let (points, length, kind) = match motion {
        Motion4::Rapid | Motion4::Feed => {
            let kind = if motion == Motion4::Rapid {
                MoveKind::Rapid
            } else {
                MoveKind::Feed
            };
            (vec![start, target], (target - start).norm(), kind)
        }
        Motion4::Cw | Motion4::Ccw => {
            let (points, length) = arc(st, motion == Motion4::Cw, target, word, opts, &err)?;
            (points, length, MoveKind::Arc)
        }
    };
    Ok(Move {
        kind,
        points: points.into_iter().map(Point3::from).collect(),
        duration: length / speed,
        length,
        block,
    })
}

/// An arc from `st.pos` to `end` (machine frame): its points within the tolerance and its length.
fn arc(
    st: &State,
    clockwise: bool,
    end: Vector3<f64>,
    word: &dyn Fn(char) -> Option<Word>,
    opts: &GcodeOptions,
    err: &dyn Fn(String) -> AppError,
) -> Result<(Vec<Vector3<f64>>, f64)> {
    let start = st.pos;
    let (u, v, n) = st.plane.axes();
    let offset_letters = ['I', 'J', 'K'];
    let (su, sv) = (start[u], start[v]);
    let (eu, ev) = (end[u], end[v]);
    let chord = ((eu - su).powi(2) + (ev - sv).powi(2)).sqrt();
    let full = chord < 1e-12;
    let (cu, cv) = if let Some(r) = word('R') {
        let r_m = r.value * st.unit;
        if full {
            return Err(err(
                "a full circle needs I, J or K: R cannot place its centre".into(),
            ));
        }
        let half = 0.5 * chord;
        if r_m.abs() + opts.tolerance < half {
            return Err(err(format!(
                "R {} is too small for an arc whose ends are {:.6} m apart",
                r.value, chord
            )));
        }
        let h = (r_m * r_m - half * half).max(0.0).sqrt();
        let (mu, mv) = (0.5 * (su + eu), 0.5 * (sv + ev));
        let (lu, lv) = (-(ev - sv) / chord, (eu - su) / chord);
        // Left of the travel for counter-clockwise, right for clockwise; negative R: the far side.
        let side = if clockwise { -1.0 } else { 1.0 } * r_m.signum();
        (mu + side * h * lu, mv + side * h * lv)
    } else {
        let off = |axis: usize| word(offset_letters[axis]).map_or(0.0, |w| w.value * st.unit);
        if word(offset_letters[u]).is_none() && word(offset_letters[v]).is_none() {
            return Err(err(format!(
                "an arc needs its centre: {} and {} (offsets from the start) or R",
                offset_letters[u], offset_letters[v]
            )));
        }
        (su + off(u), sv + off(v))
    };
    let r0 = ((su - cu).powi(2) + (sv - cv).powi(2)).sqrt();
    let r1 = ((eu - cu).powi(2) + (ev - cv).powi(2)).sqrt();
    if r0 < 1e-9 {
        return Err(err("the arc's centre is its start point".into()));
    }
    if (r1 - r0).abs() > opts.tolerance {
        return Err(err(format!(
            "the arc's end is {:.6} m off its circle (start radius {r0:.6} m, end radius {r1:.6} m; tolerance {} m)",
            (r1 - r0).abs(),
            opts.tolerance
        )));
    }
    let a0 = (sv - cv).atan2(su - cu);
    let a1 = (ev - cv).atan2(eu - cu);
    let tau = std::f64::consts::TAU;
    let ccw_sweep = if full {
        tau
    } else {
        let d = (a1 - a0).rem_euclid(tau);
        if d == 0.0 { tau } else { d }
    };
    let sweep = if clockwise {
        if full { -tau } else { ccw_sweep - tau }
    } else {
        ccw_sweep
    };
    // Chords whose sagitta r(1 − cos(Δ/2)) stays within the tolerance, at least one per quarter turn.
    let r = r0.max(r1);
    let step = if opts.tolerance >= r {
        std::f64::consts::FRAC_PI_2
    } else {
        (2.0 * (1.0 - opts.tolerance / r).acos()).min(std::f64::consts::FRAC_PI_2)
    };
    // Under joint limits, chords no longer than the pieces the timing is measured on, so
    // that the arc's turn is spread along it rather than gathered at a few corners.
    let step = if opts.max_velocity.is_some() || opts.max_acceleration.is_some() {
        step.min(2.0 * (0.5 * LIMIT_STEP / r).min(1.0).asin())
    } else {
        step
    };
    let count = ((sweep.abs() / step).ceil() as usize).max(1);
    if count > MAX_SAMPLES {
        return Err(err(format!(
            "the arc needs {count} chords to stay within {} m, more than {MAX_SAMPLES}",
            opts.tolerance
        )));
    }
    let mut points = Vec::with_capacity(count + 1);
    for k in 0..=count {
        if k == count {
            points.push(end);
            break;
        }
        let f = k as f64 / count as f64;
        let a = a0 + f * sweep;
        let rk = r0 + f * (r1 - r0);
        let mut p = start;
        p[u] = cu + rk * a.cos();
        p[v] = cv + rk * a.sin();
        p[n] = start[n] + f * (end[n] - start[n]);
        points.push(p);
    }
    let planar = 0.5 * (r0 + r1) * sweep.abs();
    let length = (planar * planar + (end[n] - start[n]).powi(2)).sqrt();
    Ok((points, length))
}

/// A program followed by `robot`'s tool point: the animation's plan, the
/// interpreted program, and the samples solved.
#[derive(Debug, Clone)]
pub struct GcodeRun {
    /// The animation: frames at [`GcodeOptions::fps`] (the rate adjusted so
    /// that the last frame falls on the program's end), every one on the path.
    pub plan: Plan,
    /// The interpreted program (program frame).
    pub program: Program,
    /// Path samples solved (the moves' points and the frames together).
    pub samples: usize,
    /// The programmed path in the arm's base frame (every move's points, arcs as chords), metres.
    pub path: Vec<Point3<f64>>,
    /// How long the motion takes, seconds: the program's time, or longer where the joints' limits slowed it.
    pub duration: f64,
    /// The moves slowed by the joints' limits, in program order.
    pub slowdowns: Vec<Slowdown>,
    /// The move with the lowest mean tool speed (dwells left out), and that speed in m/s.
    pub slowest: Option<(BlockRef, f64)>,
}

/// A move the joints could not follow at its programmed speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Slowdown {
    /// The move's block.
    pub block: BlockRef,
    /// Its time at the programmed feed, seconds.
    pub programmed: f64,
    /// Its time within the limits, seconds.
    pub actual: f64,
    /// The joint whose limit slowed it most.
    pub joint: String,
    /// Which of its limits: `velocity` or `acceleration`.
    pub limit: &'static str,
}

/// The tool's path as solved: points (base frame) with their times and blocks.
struct Dense {
    t: Vec<f64>,
    p: Vec<Point3<f64>>,
    /// Index into [`Program::blocks`] of the move each point ends.
    b: Vec<usize>,
}

/// Every move's points in the base frame, timed at the programmed speeds.
fn dense_path(program: &Program, opts: &GcodeOptions) -> Dense {
    let origin = Vector3::from(opts.origin);
    let world = |p: &Point3<f64>| Point3::from(origin + opts.plane.to_world(p.coords));
    let first_move = &program.moves[0];
    let mut d = Dense {
        t: vec![0.0],
        p: vec![world(&first_move.points[0])],
        b: vec![first_move.block],
    };
    let mut clock = 0.0;
    for m in &program.moves {
        let n = m.points.len() - 1;
        for (k, p) in m.points.iter().enumerate().skip(1) {
            d.t.push(clock + m.duration * k as f64 / n as f64);
            d.p.push(world(p));
            d.b.push(m.block);
        }
        clock += m.duration;
    }
    if let Some(last) = d.t.last_mut() {
        *last = program.duration();
    }
    d
}

/// The path with every piece at most `step` metres long (times and points
/// linear along each piece), for joint rates measured piece by piece.
fn refined(d: &Dense, step: f64) -> Dense {
    let mut out = Dense {
        t: vec![d.t[0]],
        p: vec![d.p[0]],
        b: vec![d.b[0]],
    };
    for k in 1..d.t.len() {
        let (p0, p1) = (d.p[k - 1], d.p[k]);
        let n = (((p1 - p0).norm() / step).ceil() as usize).max(1);
        for i in 1..=n {
            let f = i as f64 / n as f64;
            out.t.push(if i == n {
                d.t[k]
            } else {
                d.t[k - 1] + f * (d.t[k] - d.t[k - 1])
            });
            out.p.push(if i == n { p1 } else { p0 + (p1 - p0) * f });
            out.b.push(d.b[k]);
        }
    }
    out
}

/// Longest piece of the path whose joint rates are measured when limits are given, metres.
pub const LIMIT_STEP: f64 = 1e-3;
/// Most pieces the path is cut into for the limits (the step grows past [`LIMIT_STEP`] beyond it).
const MAX_LIMIT_PIECES: usize = 200_000;

/// What held a node's speed down: a joint and its limit (`None`: the feed).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cause {
    joint: usize,
    acceleration: bool,
}

/// The timing of the path within the joints' limits.
struct LimitedTiming {
    /// Each piece's duration, seconds.
    d: Vec<f64>,
    /// The tool's speed at each node, m/s, when the speed ramps within the
    /// pieces (acceleration limits); `None`: constant speed along each piece.
    u: Option<Vec<f64>>,
    /// What held each piece below its programmed speed (`None`: nothing did).
    cause: Vec<Option<Cause>>,
}

/// The fastest timing of the path within the feed and the joints' limits
/// (a time-optimal profile on the pieces, as TOPP computes it on a path).
///
/// Each piece k (nodes k to k + 1, length `L`, programmed time `dt`) moves
/// joint j by `c_j · L` (`c = Δq / L`, the chord's joint rate per metre).
/// * Velocity: along a piece at tool speed `u`, `|c_j| u ≤ v_j`.
/// * Without acceleration limits each piece runs at constant speed, the
///   feed or the fastest the velocity limits allow.
/// * With them the speed ramps within each piece at constant tool
///   acceleration `s̈` (so `u²` changes by `2 L s̈`), from rest at the start,
///   to rest at the end and around dwells:
///   * the joint acceleration within a piece is `c_j s̈ + κ_j u²`, with the
///     change of joint rate per metre `κ_j` at its nodes (`Δc_j / L̄`, the
///     path's curvature in joint space), and must stay within `a_j`;
///   * at a node the joint rate turns by `Δc_j u` at once: kept within `a_j`
///     times a frame (`frame`, so the frames' differences stay within it).
///
/// A forward pass takes the largest acceleration each piece allows from
/// its start, a backward pass the largest deceleration into its end, each
/// node's speed the smaller, below each node's bound.
fn limited_timing(
    q: &[Vec<f64>],
    p: &[Point3<f64>],
    dt: &[f64],
    (vmax, amax): (Option<&[f64]>, Option<&[f64]>),
    frame: f64,
) -> LimitedTiming {
    let n = dt.len();
    let dof = q.first().map_or(0, Vec::len);
    let len: Vec<f64> = (0..n).map(|k| (p[k + 1] - p[k]).norm()).collect();
    let moving = |k: usize| len[k] > 0.0;
    // Joint rate per metre of each piece.
    let c: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            (0..dof)
                .map(|j| {
                    if moving(k) {
                        (q[k + 1][j] - q[k][j]) / len[k]
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let feed: Vec<f64> = (0..n)
        .map(|k| if moving(k) { len[k] / dt[k] } else { 0.0 })
        .collect();
    // The fastest speed along each piece: the feed, and each joint's velocity limit.
    let mut cause: Vec<Option<Cause>> = vec![None; n];
    let mut top = feed.clone();
    if let Some(v) = vmax {
        for k in (0..n).filter(|k| moving(*k)) {
            for (j, vj) in v.iter().enumerate() {
                let cap = vj / c[k][j].abs();
                if cap < top[k] {
                    top[k] = cap;
                    cause[k] = Some(Cause {
                        joint: j,
                        acceleration: false,
                    });
                }
            }
        }
    }
    let Some(a) = amax else {
        let d = (0..n)
            .map(|k| if moving(k) { len[k] / top[k] } else { dt[k] })
            .collect();
        return LimitedTiming { d, u: None, cause };
    };
    // Node bounds on u² (nodes 0..=n): rest at the ends and around dwells; the
    // pieces' top speeds; the turn of the joint rates at the node.
    let mut x_max = vec![f64::INFINITY; n + 1];
    let mut node_cause: Vec<Option<Cause>> = vec![None; n + 1];
    // κ_j at each node (0 where a side does not move).
    let mut kappa = vec![vec![0.0; dof]; n + 1];
    for b in 0..=n {
        let left = b.checked_sub(1).filter(|k| moving(*k));
        let right = Some(b).filter(|k| *k < n && moving(*k));
        let (Some(l), Some(r)) = (left, right) else {
            x_max[b] = 0.0;
            continue;
        };
        x_max[b] = top[l].min(top[r]).powi(2);
        let mean = 0.5 * (len[l] + len[r]);
        for j in 0..dof {
            let turn = (c[r][j] - c[l][j]).abs();
            if turn == 0.0 {
                continue;
            }
            kappa[b][j] = turn / mean;
            let bound = (a[j] / kappa[b][j]).min((a[j] * frame / turn).powi(2));
            if bound < x_max[b] {
                x_max[b] = bound;
                node_cause[b] = Some(Cause {
                    joint: j,
                    acceleration: true,
                });
            }
        }
    }
    // The largest u² at the far end of piece k from u² = x at its near end:
    // for each joint, |c| s̈ + κ x' ≤ a with x' = x + 2 L s̈ (κ the larger of the
    // piece's two nodes), solved for x'; and the joint that binds.
    let reach = |k: usize, x: f64| -> (f64, Option<usize>) {
        let (mut best, mut joint) = (f64::INFINITY, None);
        for j in 0..dof {
            let cj = c[k][j].abs();
            let kj = kappa[k][j].max(kappa[k + 1][j]);
            if cj == 0.0 {
                continue;
            }
            let x1 = (x + 2.0 * len[k] * a[j] / cj) / (1.0 + 2.0 * len[k] * kj / cj);
            if x1 < best {
                (best, joint) = (x1, Some(j));
            }
        }
        (best, joint)
    };
    let mut x = x_max.clone();
    let mut ramp: Vec<Option<usize>> = vec![None; n + 1];
    for k in 0..n {
        if !moving(k) {
            continue;
        }
        let (x1, j) = reach(k, x[k]);
        if x1 < x[k + 1] {
            x[k + 1] = x1;
            ramp[k + 1] = j;
        }
    }
    for k in (0..n).rev() {
        if !moving(k) {
            continue;
        }
        let (x0, j) = reach(k, x[k + 1]);
        if x0 < x[k] {
            x[k] = x0;
            ramp[k] = j;
        }
    }
    let u: Vec<f64> = x.iter().map(|v| v.max(0.0).sqrt()).collect();
    let mut d = Vec::with_capacity(n);
    for k in 0..n {
        if !moving(k) {
            d.push(dt[k]);
            continue;
        }
        let dk = 2.0 * len[k] / (u[k] + u[k + 1]);
        if dk > dt[k] * (1.0 + 1e-9) && cause[k].is_none() {
            // The slower end of the piece says what held it.
            let b = if u[k] <= u[k + 1] { k } else { k + 1 };
            cause[k] = ramp[b]
                .map(|joint| Cause {
                    joint,
                    acceleration: true,
                })
                .or(node_cause[b]);
        }
        d.push(dk);
    }
    LimitedTiming {
        d,
        u: Some(u),
        cause,
    }
}

/// Checks per-joint limits: one a joint, each finite and > 0.
fn check_limits(limits: Option<&[f64]>, dof: usize, option: &'static str) -> Result<()> {
    let Some(l) = limits else { return Ok(()) };
    if l.len() != dof {
        return Err(AppError::option(
            option,
            l.len(),
            format!("needs one value a joint ({dof})"),
        ));
    }
    if let Some(v) = l.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(AppError::option(
            option,
            v,
            "each must be a finite number > 0",
        ));
    }
    Ok(())
}

/// Interprets `src` and follows it with `robot`'s tool: every move's points
/// (arcs within the tolerance) and every animation frame are solved with IK,
/// each reached continuously from the previous one, from the solution nearest
/// the middle of the limits. With joint limits
/// ([`GcodeOptions::max_velocity`], [`GcodeOptions::max_acceleration`]) the
/// path is cut into pieces of at most [`LIMIT_STEP`], solved, and each piece
/// slowed until every joint keeps within them ([`GcodeRun::slowdowns`] says
/// where); the frames then fall on the slowed timing.
///
/// # Errors
/// The errors of [`interpret`]; [`AppError::Gcode`] naming the block whose
/// point cannot be reached (the distance outside the workspace, the joint,
/// value and bound, or a jump a joint cannot make); [`AppError::Request`]
/// for a program that does not move or runs too long for [`MAX_SAMPLES`]
/// frames; [`AppError::InvalidOption`] for limits that are not one
/// positive number a joint.
pub fn follow(robot: &Robot, src: &str, file: &str, opts: &GcodeOptions) -> Result<GcodeRun> {
    let program = interpret(src, file, opts)?;
    let arm = robot.model();
    let (vmax, amax) = (
        opts.max_velocity.as_deref(),
        opts.max_acceleration.as_deref(),
    );
    check_limits(vmax, arm.dof(), "max velocity")?;
    check_limits(amax, arm.dof(), "max acceleration")?;
    if program.moves.is_empty() || program.duration() <= 0.0 {
        return Err(AppError::Request(format!(
            "{file}: the program does not move the tool (no G0, G1, G2 or G3 with coordinates)"
        )));
    }
    let pitch = if arm.has_tool_pitch() {
        Some(opts.pitch.unwrap_or(0.0))
    } else {
        None
    };
    let start = arm.mid_configuration();
    let solve = |t: Vec<f64>, d: &Dense| {
        path_trajectory(arm, t, &d.p, pitch, &start).map_err(|e| match e {
            KinError::Trajectory { index, source, .. } => {
                let b = program.blocks[d.b[index]].clone();
                let p = d.p[index];
                gcode_error(
                    file,
                    b,
                    format!("the tool point ({:.4}, {:.4}, {:.4}) m", p.x, p.y, p.z),
                    Some(*source),
                )
            }
            other => AppError::Kin(other),
        })
    };
    let mut dense = dense_path(&program, opts);
    let path = dense.p.clone();
    let mut slowdowns = Vec::new();
    // With acceleration limits the tool's speed at each node (it ramps within the pieces).
    let mut speeds: Option<Vec<f64>> = None;
    if vmax.is_some() || amax.is_some() {
        let step = LIMIT_STEP.max(program.length() / MAX_LIMIT_PIECES as f64);
        dense = refined(&dense, step);
        let solved = solve(dense.t.clone(), &dense)?;
        let dt: Vec<f64> = dense.t.windows(2).map(|w| w[1] - w[0]).collect();
        let timing = limited_timing(&solved.q, &dense.p, &dt, (vmax, amax), 1.0 / opts.fps);
        let mut clock = 0.0;
        for (k, dk) in timing.d.iter().enumerate() {
            clock += dk;
            dense.t[k + 1] = clock;
        }
        slowdowns = slowed_moves(&program, &dense, &dt, &timing, arm.joints());
        speeds = timing.u;
    }
    let duration = dense.t[dense.t.len() - 1];
    let frames = (duration * opts.fps).round() as usize + 1;
    if frames > MAX_SAMPLES {
        return Err(AppError::Request(format!(
            "{file}: the program runs {duration:.1} s, {frames} frames at {} frames/s, more than {MAX_SAMPLES}: lower the fps",
            opts.fps
        )));
    }
    let frames = frames.max(2);
    // The frames merged in, each on the piece it falls on.
    let frame_time = |k: usize| duration * k as f64 / (frames - 1) as f64;
    let mut all = Dense {
        t: Vec::new(),
        p: Vec::new(),
        b: Vec::new(),
    };
    let mut frame_at = Vec::with_capacity(frames);
    let mut d = 0;
    for f in 0..frames {
        let tf = frame_time(f);
        while d < dense.t.len() && dense.t[d] <= tf {
            all.t.push(dense.t[d]);
            all.p.push(dense.p[d]);
            all.b.push(dense.b[d]);
            d += 1;
        }
        if all.t.last() == Some(&tf) || d == dense.t.len() {
            frame_at.push(all.t.len() - 1);
            continue;
        }
        let (t0, t1) = (dense.t[d - 1], dense.t[d]);
        let s = match &speeds {
            // The tool ramps from u0 to u1 at constant acceleration over the piece.
            Some(u) => {
                let (u0, u1, tau, span) = (u[d - 1], u[d], tf - t0, t1 - t0);
                let length = (dense.p[d] - dense.p[d - 1]).norm();
                if length > 0.0 {
                    ((u0 * tau + 0.5 * (u1 - u0) / span * tau * tau) / length).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            }
            None => (tf - t0) / (t1 - t0),
        };
        all.t.push(tf);
        all.p
            .push(dense.p[d - 1] + (dense.p[d] - dense.p[d - 1]) * s);
        all.b.push(dense.b[d]);
        frame_at.push(all.t.len() - 1);
    }
    for k in d..dense.t.len() {
        all.t.push(dense.t[k]);
        all.p.push(dense.p[k]);
        all.b.push(dense.b[k]);
    }
    let samples = all.t.len();
    let traj = solve(all.t.clone(), &all)?;
    let q: Vec<Vec<f64>> = frame_at.iter().map(|&i| traj.q[i].clone()).collect();
    let times: Vec<f64> = (0..frames).map(frame_time).collect();
    let fps = (frames - 1) as f64 / duration;
    let (first, last) = (all.p[0], all.p[all.p.len() - 1]);
    let mut plan = Plan::from_trajectory(
        robot,
        rprkin_kin::Trajectory { t: times, q },
        Motion::inverse(
            [first.x, first.y, first.z],
            [last.x, last.y, last.z],
            pitch.map(|p| (p, p)),
        ),
        PathKind::Cartesian,
        Profile::Linear,
        fps.clamp(MIN_FPS, MAX_FPS),
    )?;
    plan.program_path.clone_from(&path);
    let slowest = slowest_move(&program, &dense);
    Ok(GcodeRun {
        plan,
        program,
        samples,
        path,
        duration,
        slowdowns,
        slowest,
    })
}

/// Each move's programmed and slowed time (by block), and the joint and
/// limit that slowed its most-slowed piece; the moves not slowed left out.
fn slowed_moves(
    program: &Program,
    dense: &Dense,
    programmed: &[f64],
    timing: &LimitedTiming,
    joints: &[rprkin_kin::Joint],
) -> Vec<Slowdown> {
    // Per block: programmed and actual time, and the cause of its most-slowed piece.
    let mut out: Vec<(usize, f64, f64, Option<Cause>)> = Vec::new();
    let mut worst = 1.0;
    for (k, (&wanted, &took)) in programmed.iter().zip(&timing.d).enumerate() {
        let b = dense.b[k + 1];
        if out.last().is_none_or(|o| o.0 != b) {
            out.push((b, 0.0, 0.0, None));
            worst = 1.0;
        }
        let Some(o) = out.last_mut() else { continue };
        o.1 += wanted;
        o.2 += took;
        let factor = took / wanted;
        if let Some(c) = timing.cause[k]
            && factor > worst
        {
            (o.3, worst) = (Some(c), factor);
        }
    }
    out.into_iter()
        .filter(|o| o.2 > o.1 * (1.0 + 1e-9))
        .filter_map(|(b, programmed, actual, c)| {
            let c = c?;
            Some(Slowdown {
                block: program.blocks[b].clone(),
                programmed,
                actual,
                joint: joints[c.joint].name.clone(),
                limit: if c.acceleration {
                    "acceleration"
                } else {
                    "velocity"
                },
            })
        })
        .collect()
}

/// The move with the lowest mean tool speed over its (final) time, dwells left out.
fn slowest_move(program: &Program, dense: &Dense) -> Option<(BlockRef, f64)> {
    let mut per: Vec<(usize, f64, f64)> = Vec::new();
    for k in 1..dense.t.len() {
        let b = dense.b[k];
        if per.last().is_none_or(|o| o.0 != b) {
            per.push((b, 0.0, 0.0));
        }
        if let Some(o) = per.last_mut() {
            o.1 += (dense.p[k] - dense.p[k - 1]).norm();
            o.2 += dense.t[k] - dense.t[k - 1];
        }
    }
    per.into_iter()
        .filter(|o| o.1 > 0.0 && o.2 > 0.0)
        .map(|(b, len, t)| (b, len / t))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(b, v)| (program.blocks[b].clone(), v))
}

#[cfg(test)]
mod tests;
