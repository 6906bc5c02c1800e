//! ROBOTIS RoboPlus Motion files (`.mtn`): text, one `key=values` per line.
//!
//! ```text
//! type=motion
//! version=1.01
//! enable=0 1 1 ... (26 flags, one per ID 0-25)
//! page_begin
//! name=Clap
//! compliance=5 5 ... (26 values)
//! play_param=next exit repeat speed_rate inertial_force
//! step=p0 p1 ... p25 pause_s time_s
//! page_end
//! ```
//!
//! Pages are numbered from 1 in the order they appear (RoboPlus's page numbers). A step's 26
//! positions are raw AX-12A positions per ID; the pause is held after the move, the time is the
//! move's. `play_param` is read as RoboPlus writes it (ROBOTIS's own Type A file,
//! `hw/robot/bio_prm_humanoidtypea_en.mtn`, has `play_param=0 0 1 1.0 32` and `33 33 1 2.1 5`):
//! the next page (0: none), the exit page (0: none), the repeat count, the speed rate as a
//! decimal (1.0 plays as written, 2.0 twice as fast: every move and pause lasts time / rate),
//! and the control inertial force, a whole number (32, 5 and 4 in that file). The inertial force
//! is RoboPlus's setting of how softly the controller ramps a move's speed up and down; this
//! player shapes every move with a minimum-jerk profile instead (see `motion`), so it keeps the
//! value for whoever reads the page but does not use it. Keys this player does not use (`motor_type=`, RoboPlus's later additions) are kept
//! out of the way, not refused, so files from newer RoboPlus versions still play; a malformed
//! line of a known key is refused with its line number.

/// IDs a motion file covers (0-25).
pub const SLOTS: usize = 26;

/// The fastest speed rate a page may have. ROBOTIS's Type A file goes up to 2.7; a rate much
/// above that would fling the limbs, and 32 (the byte that stood for 1.0 in older tools) must
/// not be read as 32 times as fast.
pub const MAX_SPEED_RATE: f64 = 8.0;

/// Why a motion file was refused.
#[derive(Debug, thiserror::Error)]
pub enum MtnError {
    /// It could not be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// What the system said.
        error: std::io::Error,
    },
    /// A line is not what its key needs.
    #[error("{file}:{line}: {why}")]
    Line {
        /// The file's name.
        file: String,
        /// Line number from 1.
        line: usize,
        /// What is wrong.
        why: String,
    },
}

/// One keyframe: where every enabled servo goes, how long the move takes, how long it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Raw AX-12A positions, by ID.
    pub positions: [u16; SLOTS],
    /// Time held after reaching them, seconds.
    pub pause_s: f64,
    /// Time the move takes, seconds.
    pub time_s: f64,
}

/// One page: a named sequence of steps and how it chains.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Its number (from 1).
    pub number: usize,
    /// Its name.
    pub name: String,
    /// Compliance per ID (RoboPlus's 1-7 scale; 0 where not given).
    pub compliance: [u8; SLOTS],
    /// The page played after this one (0: none).
    pub next: usize,
    /// The page played when stopping in this one (0: none).
    pub exit: usize,
    /// Times the page plays before going on (at least 1).
    pub repeat: u32,
    /// Playback speed rate, 1.0 = as written: every move and pause lasts its time / rate.
    pub speed_rate: f64,
    /// RoboPlus's control inertial force (how softly its controller ramps a move's speed): kept
    /// as the file gives it, not used by this player, which shapes moves by minimum jerk.
    pub inertial_force: u32,
    /// The keyframes.
    pub steps: Vec<Step>,
}

/// A parsed motion file.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFile {
    /// Which IDs the file drives.
    pub enabled: [bool; SLOTS],
    /// Its pages, in order.
    pub pages: Vec<Page>,
}

impl MotionFile {
    /// Reads and parses a file.
    pub fn read(path: &std::path::Path) -> Result<Self, MtnError> {
        let text = bica_os::fs::read_input_text(
            path,
            bica_os::fs::Input {
                what: "a motion file",
                max_bytes: 4 * 1024 * 1024,
            },
        )
        .map_err(|source| MtnError::Read {
            path: path.display().to_string(),
            error: source,
        })?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// The page named `name` (case-insensitive).
    pub fn page_named(&self, name: &str) -> Option<&Page> {
        self.pages
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }

    /// Page number `n` (from 1).
    pub fn page(&self, n: usize) -> Option<&Page> {
        n.checked_sub(1).and_then(|i| self.pages.get(i))
    }

    /// The page a user means by `which`: a page number (from 1), or else a page name
    /// (case-insensitive). A name of digits only is taken as a number.
    pub fn select(&self, which: &str) -> Option<&Page> {
        let which = which.trim();
        match which.parse::<usize>() {
            Ok(n) => self.page(n),
            Err(_) => self.page_named(which),
        }
    }

    /// The pages that have a name, in order (the ones a user plays; unnamed pages are the
    /// continuations they chain to).
    pub fn named_pages(&self) -> impl Iterator<Item = &Page> {
        self.pages.iter().filter(|p| !p.name.is_empty())
    }

    /// How long a motion started at page `n` plays, seconds, following its repeats and next
    /// pages at their speed rates; `None` when it loops (it comes back to a page it played:
    /// it plays until stopped) or `n` is no page. A chain into a missing or empty page ends there.
    pub fn duration_s(&self, n: usize) -> Option<f64> {
        let mut played = vec![false; self.pages.len() + 1];
        let (mut total, mut at) = (0.0, n);
        while let Some(p) = self.page(at).filter(|p| !p.steps.is_empty()) {
            if std::mem::replace(&mut played[at], true) {
                return None;
            }
            let once: f64 = p.steps.iter().map(|s| s.time_s + s.pause_s).sum();
            total += once * f64::from(p.repeat) / p.speed_rate;
            at = p.next;
        }
        (at != n).then_some(total)
    }

    /// Parses `text`; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self, MtnError> {
        let mut enabled = None;
        let mut pages = Vec::new();
        let mut page: Option<Page> = None;
        let mut typed = false;
        for (i, raw) in text.lines().enumerate() {
            let n = i + 1;
            let bad = |why: String| MtnError::Line {
                file: file.to_owned(),
                line: n,
                why,
            };
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            let (key, value) = match line.split_once('=') {
                Some((k, v)) => (k.trim(), v.trim()),
                None => (line, ""),
            };
            match key {
                "type" => {
                    if value != "motion" {
                        return Err(bad(format!("type is `{value}`, not `motion`")));
                    }
                    typed = true;
                }
                "enable" => {
                    let flags: [u32; SLOTS] = numbers(value).map_err(bad)?;
                    enabled = Some(flags.map(|f| f != 0));
                }
                "page_begin" => {
                    if page.is_some() {
                        return Err(bad("page_begin inside a page".into()));
                    }
                    page = Some(Page {
                        number: pages.len() + 1,
                        name: String::new(),
                        compliance: [0; SLOTS],
                        next: 0,
                        exit: 0,
                        repeat: 1,
                        speed_rate: 1.0,
                        inertial_force: 32,
                        steps: Vec::new(),
                    });
                }
                "page_end" => match page.take() {
                    Some(p) => pages.push(p),
                    None => return Err(bad("page_end without page_begin".into())),
                },
                "name" | "compliance" | "play_param" | "step" => {
                    let Some(p) = page.as_mut() else {
                        return Err(bad(format!("{key}= outside a page")));
                    };
                    match key {
                        "name" => p.name = value.to_owned(),
                        "compliance" => {
                            let c: [u32; SLOTS] = numbers(value).map_err(bad)?;
                            p.compliance = c.map(|v| v.min(255) as u8);
                        }
                        "play_param" => {
                            let pp = play_param(value).map_err(bad)?;
                            (p.next, p.exit, p.repeat) = (pp.next, pp.exit, pp.repeat);
                            (p.speed_rate, p.inertial_force) = (pp.speed_rate, pp.inertial_force);
                        }
                        _ => p.steps.push(step(value).map_err(bad)?),
                    }
                }
                // other keys (version=, motor_type=, later RoboPlus additions) do not change
                // how a page plays
                _ => {}
            }
        }
        let end = |why: &str| MtnError::Line {
            file: file.to_owned(),
            line: text.lines().count(),
            why: why.to_owned(),
        };
        if page.is_some() {
            return Err(end("the last page has no page_end"));
        }
        if !typed {
            return Err(end("no `type=motion` line: not a RoboPlus motion file"));
        }
        let Some(enabled) = enabled else {
            return Err(end("no `enable=` line"));
        };
        for p in &pages {
            for (what, target) in [("next", p.next), ("exit", p.exit)] {
                if target > pages.len() {
                    return Err(end(&format!(
                        "page {} ({}) names {what} page {target}; the file has {}",
                        p.number,
                        p.name,
                        pages.len()
                    )));
                }
            }
        }
        Ok(Self { enabled, pages })
    }
}

/// A `play_param=` line's values.
struct PlayParam {
    next: usize,
    exit: usize,
    repeat: u32,
    speed_rate: f64,
    inertial_force: u32,
}

/// `next exit repeat speed_rate inertial_force`: whole numbers but the speed rate, a decimal.
fn play_param(text: &str) -> Result<PlayParam, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let [next, exit, repeat, rate, inertia] = words[..] else {
        return Err(format!(
            "play_param: {} values, expected 5 (next page, exit page, repeat, speed rate, \
             inertial force)",
            words.len()
        ));
    };
    let whole = |what: &str, w: &str| {
        w.parse::<u32>()
            .map_err(|_| format!("play_param: {what} `{w}` is not a whole number"))
    };
    let speed_rate = rate
        .parse::<f64>()
        .ok()
        .filter(|r| r.is_finite() && *r > 0.0 && *r <= MAX_SPEED_RATE)
        .ok_or_else(|| {
            format!(
                "play_param: speed rate `{rate}` is not a rate above 0 and at most \
                 {MAX_SPEED_RATE} (1.0 plays as written)"
            )
        })?;
    Ok(PlayParam {
        next: whole("next page", next)? as usize,
        exit: whole("exit page", exit)? as usize,
        repeat: whole("repeat", repeat)?.max(1),
        speed_rate,
        inertial_force: whole("inertial force", inertia)?,
    })
}

/// Exactly `N` whitespace-separated integers.
fn numbers<const N: usize>(text: &str) -> Result<[u32; N], String> {
    let mut out = [0u32; N];
    let mut count = 0;
    for word in text.split_whitespace() {
        if count == N {
            return Err(format!("more than {N} values"));
        }
        out[count] = word
            .parse()
            .map_err(|_| format!("`{word}` is not a whole number"))?;
        count += 1;
    }
    if count != N {
        return Err(format!("{count} values, expected {N}"));
    }
    Ok(out)
}

/// A `step=` line: 26 positions (0-1023), a pause and a time in seconds.
fn step(text: &str) -> Result<Step, String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    if words.len() != SLOTS + 2 {
        return Err(format!(
            "step: {} values, expected {SLOTS} positions, a pause and a time",
            words.len()
        ));
    }
    let mut positions = [0u16; SLOTS];
    for (p, w) in positions.iter_mut().zip(&words) {
        *p = w
            .parse::<u16>()
            .ok()
            .filter(|&v| v <= 1023)
            .ok_or_else(|| format!("step: `{w}` is not a position (0-1023)"))?;
    }
    let seconds = |w: &str| {
        w.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && (0.0..=60.0).contains(v))
            .ok_or_else(|| format!("step: `{w}` is not a time (0-60 s)"))
    };
    Ok(Step {
        positions,
        pause_s: seconds(words[SLOTS])?,
        time_s: seconds(words[SLOTS + 1])?,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn line(values: impl IntoIterator<Item = u32>) -> String {
        values
            .into_iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// A file of two pages: "wave" (two steps, repeated twice, then page 2) and "rest".
    pub(crate) fn two_pages() -> String {
        let all = |v: u32| line(std::iter::repeat_n(v, SLOTS));
        let enable = line((0..SLOTS as u32).map(|i| u32::from((1..=18).contains(&i))));
        format!(
            "type=motion\nversion=1.01\nenable={enable}\nmotor_type={}\n\
             page_begin\nname=wave\ncompliance={}\nplay_param=2 0 2 1.0 32\n\
             step={} 0.1 0.5\nstep={} 0 0.25\npage_end\n\
             page_begin\nname=rest\ncompliance={}\nplay_param=0 0 1 2.0 5\n\
             step={} 0 1.0\npage_end\n",
            all(0),
            all(5),
            all(400),
            all(600),
            all(5),
            all(512),
        )
    }

    #[test]
    fn a_roboplus_file_parses_into_its_pages() {
        let f = MotionFile::parse("t.mtn", &two_pages()).unwrap();
        assert_eq!(f.pages.len(), 2);
        assert!(f.enabled[1] && f.enabled[18] && !f.enabled[0] && !f.enabled[19]);
        let wave = f.page_named("WAVE").unwrap();
        assert_eq!(
            (wave.number, wave.next, wave.repeat, wave.speed_rate),
            (1, 2, 2, 1.0)
        );
        assert_eq!(wave.inertial_force, 32);
        assert_eq!(wave.steps.len(), 2);
        assert_eq!(wave.steps[0].positions[7], 400);
        assert_eq!((wave.steps[0].pause_s, wave.steps[0].time_s), (0.1, 0.5));
        assert_eq!(f.page(2).unwrap().name, "rest");
        let rest = f.page(2).unwrap();
        assert_eq!((rest.speed_rate, rest.inertial_force), (2.0, 5));
        // chosen by name or by number
        assert_eq!(f.select("Rest").unwrap().number, 2);
        assert_eq!(f.select(" 1 ").unwrap().name, "wave");
        assert!(f.select("3").is_none() && f.select("walk").is_none());
        // wave: (0.6 + 0.25) twice at rate 1, then rest: 1.0 at rate 2
        assert!((f.duration_s(1).unwrap() - 2.2).abs() < 1e-9);
        assert!((f.duration_s(2).unwrap() - 0.5).abs() < 1e-9);
        assert!(f.page(0).is_none() && f.page(3).is_none());
    }

    #[test]
    fn malformed_lines_are_refused_with_their_line_number() {
        let good = two_pages();
        // the file's lines: 1 type, 3 enable, 5 page_begin, 6 name, 8 play_param, 9-10 steps,
        // 11 page_end, 12 page_begin
        let cases = [
            (good.replace("step=400", "step=1400"), "line 9", "1400"),
            (good.replace(" 0.1 0.5", " 0.1"), "line 9", "values"),
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 2 0 32"),
                "line 8",
                "speed rate `0`",
            ),
            // the byte form of older tools: 32 times as fast is refused, not played
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 2 32 32"),
                "line 8",
                "speed rate `32`",
            ),
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 2 NaN 32"),
                "line 8",
                "speed rate `NaN`",
            ),
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 2 1.0 3.5"),
                "line 8",
                "inertial force `3.5`",
            ),
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 2 1.0"),
                "line 8",
                "4 values, expected 5",
            ),
            (
                good.replace("play_param=2 0 2 1.0 32", "play_param=2 0 1.5 1.0 32"),
                "line 8",
                "repeat `1.5`",
            ),
            (
                good.replace("play_param=2 0 2", "play_param=9 0 2"),
                "",
                "next page 9",
            ),
            (
                good.replace("type=motion", "type=bucket"),
                "line 1",
                "bucket",
            ),
            (
                good.replacen("page_end\n", "", 1),
                "line 11",
                "page_begin inside a page",
            ),
            (
                good.replace("name=wave", "page_end"),
                "line 7",
                "outside a page",
            ),
            (good.replace("enable=", "enabled="), "", "no `enable=` line"),
        ];
        for (text, at, what) in cases {
            let e = MotionFile::parse("t.mtn", &text).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
            if !at.is_empty() {
                assert!(e.contains(&format!("t.mtn:{}", &at[5..])), "{e}");
            }
        }
        let e = MotionFile::read(std::path::Path::new("/nonexistent/x.mtn")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/x.mtn"));
    }
}
