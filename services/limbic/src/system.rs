//! The three regions and their tissue wired as the thesis's Appendix A loop runs them: each
//! perceived event is appraised by the amygdala, enters the hippocampus's working memory with
//! its appraisal, and moves the basal ganglia's input with the amygdala's reward and the
//! hippocampus's performance and episodic response; every tick integrates all fields and the
//! tissue, and the basal ganglia commit to an action once their field has settled.

use serde::{Deserialize, Serialize};

use crate::amygdala::{Amygdala, AmygdalaParams, AmygdalaState};
use crate::basal_ganglia::ProceduralMemory;
use crate::basal_ganglia::{BasalGanglia, BasalGangliaParams, Decision};
use crate::error::ConfigError;
use crate::hippocampus::{Hippocampus, HippocampusParams, HippocampusState};
use crate::memory::{Memories, MemoryError};
use crate::substrate::{ModelKind, ModelParams};
use crate::tissue::{Tissue, TissueParams, TissueState};

/// The limbic system's parameters: the model, and one table per region.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimbicParams {
    /// What the three regions compute on: neural fields (the default) or neural masses.
    pub model: ModelParams,
    /// The amygdala.
    pub amygdala: AmygdalaParams,
    /// The hippocampus.
    pub hippocampus: HippocampusParams,
    /// The basal ganglia.
    pub basal_ganglia: BasalGangliaParams,
    /// The neural tissue under them.
    pub tissue: TissueParams,
}

/// Why a parameters file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    /// It could not be read.
    #[error("limbic parameters {path}: {error}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// It is not TOML, or holds an unknown key or a value of the wrong type.
    #[error("limbic parameters {path}: {why}")]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong, with the key's path.
        why: String,
    },
}

impl LimbicParams {
    /// Parameters from a TOML file over the defaults (a file needs only what it changes);
    /// every unknown key is refused by its path. The values are checked when the system is
    /// built.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ParamsFileError> {
        let input = bica_os::fs::Input {
            what: "a parameters file",
            max_bytes: 1024 * 1024,
        };
        let text =
            bica_os::fs::read_input_text(path, input).map_err(|source| ParamsFileError::Read {
                path: path.to_owned(),
                error: source,
            })?;
        let parse = |why: String| ParamsFileError::Parse {
            path: path.to_owned(),
            why,
        };
        let value: toml::Value = toml::from_str(&text).map_err(|e| parse(e.to_string()))?;
        serde_path_to_error::deserialize(value).map_err(|e| parse(e.to_string()))
    }
}

/// One perceived event: the partner's answer to the robot's request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// How long the answer took (s).
    pub response_time_s: f32,
    /// The error of the recognised gesture (larger = worse).
    pub gesture_error: f32,
    /// Whether the answer was correct (the TF bit).
    pub correct: bool,
}

/// Everything one tick produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbicTick {
    /// Ticks since start.
    pub tick: u64,
    /// Simulated time since start (ms), at the end of this tick.
    pub time_ms: f64,
    /// The amygdala's state.
    pub amygdala: AmygdalaState,
    /// The hippocampus's state.
    pub hippocampus: HippocampusState,
    /// The basal ganglia's peak activation.
    pub bg_peak_activity: f32,
    /// The basal ganglia's latest choice (the one made this tick, or before).
    pub decision: Option<Decision>,
    /// Whether `decision` was made in this tick.
    pub decided_now: bool,
    /// The tissue's rates and potentials.
    pub tissue: TissueState,
}

/// The limbic system.
#[derive(Debug)]
pub struct LimbicSystem {
    amygdala: Amygdala,
    hippocampus: Hippocampus,
    basal_ganglia: BasalGanglia,
    tissue: Tissue,
    period_ms: f32,
    tick: u64,
    /// Simulated time (us), whole: the periods are, and whole numbers add up exactly.
    time_us: u64,
    events: u64,
    refused: u64,
}

/// A field's activation mapped to 0..1 for the tissue (its sigmoid at the peak).
fn activity(u: f32) -> f32 {
    1.0 / (1.0 + (-u).exp())
}

/// The key of the tick period in the system's configuration.
pub const PERIOD_KEY: &str = "daemons.limbic.period_us";

/// Longest tick (us): the longest tested against 1 ms. The regions' fields take one first-order
/// step per tick, and their error grows with it (measured to 10 ms in docs/limbic.md).
pub const MAX_PERIOD_US: u64 = 2000;

/// The tick periods (us) the system runs at: whole fractions of the tissue network's 1 ms step
/// (it steps every few ticks), and whole milliseconds up to [`MAX_PERIOD_US`] (it steps several
/// times a tick); at least the configuration's least period, 100 us.
pub fn allowed_periods_us() -> impl Iterator<Item = u64> {
    (100..=MAX_PERIOD_US).filter(|&us| 1000 % us == 0 || us % 1000 == 0)
}

/// Refuses a tick period the system does not run at, by its key, with the allowed values.
pub fn check_period(period_us: u64) -> Result<(), ConfigError> {
    if allowed_periods_us().any(|us| us == period_us) {
        return Ok(());
    }
    let allowed: Vec<String> = allowed_periods_us().map(|us| us.to_string()).collect();
    Err(ConfigError::new(
        "daemons.limbic",
        "period_us",
        format!(
            "{period_us} us is not a period the limbic system runs at; allowed: {} (the tissue's \
             spiking network steps every 1 ms, so a tick is a whole fraction or a whole number \
             of 1 ms; the fields' steps are tested against 1 ms up to {MAX_PERIOD_US} us)",
            allowed.join(", ")
        ),
    ))
}

impl LimbicSystem {
    /// The system at rest, with empty memories, on the 1 ms tick.
    pub fn new(params: LimbicParams) -> Result<Self, ConfigError> {
        Self::with_period(params, 1000)
    }

    /// The system at rest, with empty memories, for ticks of `period_us` (see
    /// [`check_period`]).
    pub fn with_period(params: LimbicParams, period_us: u64) -> Result<Self, ConfigError> {
        check_period(period_us)?;
        params
            .model
            .mass
            .validate()
            .map_err(|e| ConfigError::new("model", "mass", e.to_string()))?;
        Ok(Self {
            amygdala: Amygdala::new(params.amygdala, &params.model)?,
            hippocampus: Hippocampus::new(params.hippocampus, &params.model)?,
            basal_ganglia: BasalGanglia::new(params.basal_ganglia, &params.model)?,
            tissue: Tissue::new(params.tissue)?,
            period_ms: period_us as f32 / 1000.0,
            tick: 0,
            time_us: 0,
            events: 0,
            refused: 0,
        })
    }

    /// One perceived event through the three regions. An event whose response time or error is
    /// not a valid number is refused (counted, nothing changes); returns whether it was taken.
    pub fn perceive(&mut self, event: &Event) -> bool {
        let Some(reward_am) = self
            .amygdala
            .perceive(event.response_time_s, event.gesture_error)
        else {
            self.refused += 1;
            return false;
        };
        let a = self.amygdala.state();
        self.hippocampus
            .perceive(event.correct, a.arousal, a.valence);
        let h = self.hippocampus.state();
        self.basal_ganglia
            .perceive(reward_am, h.performance, h.episodic_response);
        self.events += 1;
        true
    }

    /// The tick period the system was built for (ms).
    pub fn period_ms(&self) -> f32 {
        self.period_ms
    }

    /// Advances everything by one tick of `dt_ms`, normally [`Self::period_ms`]: any length
    /// runs, but only the built period was checked against those the system is tested at.
    /// Never allocates.
    pub fn step(&mut self, dt_ms: f32) -> LimbicTick {
        self.amygdala.step(dt_ms);
        self.hippocampus.step(dt_ms);
        let decided = self.basal_ganglia.step(dt_ms);
        let (a, h) = (self.amygdala.state(), self.hippocampus.state());
        let bg = self.basal_ganglia.peak_activity();
        let tissue = self.tissue.step(
            dt_ms,
            [
                activity(a.peak_activity),
                activity(h.peak_activity),
                activity(bg),
            ],
        );
        self.tick += 1;
        self.time_us += (f64::from(dt_ms) * 1000.0).round().max(0.0) as u64;
        LimbicTick {
            tick: self.tick,
            time_ms: self.time_us as f64 / 1000.0,
            amygdala: a,
            hippocampus: h,
            bg_peak_activity: bg,
            decision: self.basal_ganglia.last(),
            decided_now: decided.is_some(),
            tissue,
        }
    }

    /// The model the regions compute on.
    pub fn model(&self) -> ModelKind {
        self.amygdala.field().kind()
    }

    /// Events taken and refused so far.
    pub fn events(&self) -> (u64, u64) {
        (self.events, self.refused)
    }

    /// Empty memories shaped for this system (a buffer for [`Self::copy_memories`]).
    pub fn empty_memories(&self) -> Memories {
        let (units, dim) = self.hippocampus.map_shape();
        Memories::empty(self.amygdala.cells(), units, dim)
    }

    /// Copies the three memories into `into` (shaped by [`Self::empty_memories`]), without
    /// allocating: the loop thread can do it and hand the buffer to a writer.
    pub fn copy_memories(&self, into: &mut Memories) {
        into.procedural = *self.basal_ganglia.memory().values();
        into.emotional.copy_from_slice(self.amygdala.memory());
        into.episodic.copy_from_slice(self.hippocampus.prototypes());
    }

    /// Restores the three memories (loaded from `path`): refused, and nothing changed, unless
    /// they fit this system's shapes and hold sound values.
    pub fn restore(&mut self, m: &Memories, path: &std::path::Path) -> Result<(), MemoryError> {
        let (units, dim) = self.hippocampus.map_shape();
        m.check_shape(self.amygdala.cells(), units, dim, path)?;
        let mismatch = |e: ConfigError| MemoryError::Mismatch {
            path: path.to_owned(),
            why: e.to_string(),
        };
        let procedural = ProceduralMemory::from_values(m.procedural).map_err(mismatch)?;
        // all or nothing: the amygdala's old gains come back if the map refuses
        let old = self.amygdala.memory().to_vec();
        self.amygdala.set_memory(&m.emotional).map_err(mismatch)?;
        if let Err(e) = self.hippocampus.set_prototypes(&m.episodic) {
            self.amygdala
                .set_memory(&old)
                .expect("the gains it held a moment ago");
            return Err(mismatch(e));
        }
        self.basal_ganglia.set_memory(procedural);
        Ok(())
    }

    /// The amygdala.
    pub fn amygdala(&self) -> &Amygdala {
        &self.amygdala
    }

    /// The hippocampus.
    pub fn hippocampus(&self) -> &Hippocampus {
        &self.hippocampus
    }

    /// The basal ganglia.
    pub fn basal_ganglia(&self) -> &BasalGanglia {
        &self.basal_ganglia
    }

    /// The basal ganglia, to restore their memory.
    pub fn basal_ganglia_mut(&mut self) -> &mut BasalGanglia {
        &mut self.basal_ganglia
    }

    /// The amygdala, to restore its memory.
    pub fn amygdala_mut(&mut self) -> &mut Amygdala {
        &mut self.amygdala
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emotion::Emotion;
    use crate::equations::{ActionSet, BgState};

    /// `n` events 1.5 s apart; the ticks' decisions made on the way.
    fn play(s: &mut LimbicSystem, n: usize, event: Event) -> Vec<Decision> {
        let mut made = Vec::new();
        for _ in 0..n {
            assert!(s.perceive(&event));
            for _ in 0..1500 {
                let t = s.step(1.0);
                if t.decided_now {
                    made.extend(t.decision);
                }
            }
        }
        made
    }

    #[test]
    fn a_good_session_makes_the_robot_happy_and_choose_from_a1_a_poor_one_from_a4() {
        for kind in ModelKind::ALL {
            let params = LimbicParams {
                model: ModelParams::of(kind),
                ..LimbicParams::default()
            };
            let mut s = LimbicSystem::new(params).unwrap();
            assert_eq!(s.model(), kind);
            let good = Event {
                response_time_s: 0.5,
                gesture_error: 2.0,
                correct: true,
            };
            let made = play(&mut s, 14, good);
            assert_eq!(made.len(), 14, "one choice per event");
            let t = s.step(1.0);
            assert!(
                matches!(t.amygdala.emotion, Emotion::Excited | Emotion::Happy),
                "{t:?}"
            );
            assert!(t.hippocampus.performance >= 0.9, "{t:?}");
            let last = made.last().unwrap();
            assert_eq!(
                (last.state, last.set),
                (BgState::S1, ActionSet::A1),
                "{last:?}"
            );

            let poor = Event {
                response_time_s: 6.0,
                gesture_error: 60.0,
                correct: false,
            };
            let made = play(&mut s, 14, poor);
            let t = s.step(1.0);
            assert!(
                matches!(t.amygdala.emotion, Emotion::Sad | Emotion::Depressed),
                "{t:?}"
            );
            assert!(t.hippocampus.performance <= 0.1, "{t:?}");
            let last = made.last().unwrap();
            assert_eq!(
                (last.state, last.set),
                (BgState::S4, ActionSet::A4),
                "{last:?}"
            );
            // the tissue followed: rates and potentials are numbers
            assert!(t.tissue.rates_hz.iter().all(|r| r.is_finite() && *r >= 0.0));
        }
    }

    #[test]
    fn memories_copied_out_restore_into_a_fresh_system() {
        let mut s = LimbicSystem::new(LimbicParams::default()).unwrap();
        let good = Event {
            response_time_s: 0.5,
            gesture_error: 2.0,
            correct: true,
        };
        play(&mut s, 6, good);
        let mut saved = s.empty_memories();
        s.copy_memories(&mut saved);
        assert!(saved.emotional.iter().any(|&g| g > 0.0));
        assert!(saved.procedural.iter().flatten().any(|&v| v != 0.0));
        let mut fresh = LimbicSystem::new(LimbicParams::default()).unwrap();
        let path = std::path::Path::new("limbic.mem");
        fresh.restore(&saved, path).unwrap();
        let mut again = fresh.empty_memories();
        fresh.copy_memories(&mut again);
        assert_eq!(again, saved);
        // a memory out of the amygdala's range is refused, and nothing changes
        let mut bad = saved.clone();
        bad.emotional[0] = 5.0;
        bad.procedural[0][0] = 123.0;
        let mut other = LimbicSystem::new(LimbicParams::default()).unwrap();
        assert!(other.restore(&bad, path).is_err());
        let mut untouched = other.empty_memories();
        other.copy_memories(&mut untouched);
        assert_eq!(untouched.procedural, [[0.0; 7]; 4]);
        assert!(untouched.emotional.iter().all(|&g| g == 0.0));
    }

    #[test]
    fn a_parameters_file_changes_only_what_it_names_and_refuses_unknown_keys() {
        let dir = tempfile::Builder::new()
            .prefix("bica-params-")
            .tempdir()
            .unwrap()
            .keep();
        let good = dir.join("good.toml");
        std::fs::write(
            &good,
            "[amygdala]\nadrenaline = 2.0\n[basal_ganglia]\nexploration = 0.0\n",
        )
        .unwrap();
        let p = LimbicParams::from_file(&good).unwrap();
        assert_eq!(p.amygdala.adrenaline, 2.0);
        assert_eq!(p.basal_ganglia.exploration, 0.0);
        assert_eq!(p.hippocampus, LimbicParams::default().hippocampus);
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, "[amygdala]\nadrenalin = 2.0\n").unwrap();
        let e = LimbicParams::from_file(&bad).unwrap_err().to_string();
        assert!(e.contains("adrenalin") && e.contains("bad.toml"), "{e}");
        // down in the neural library's parameters too
        std::fs::write(
            &bad,
            "[basal_ganglia.field.kernel.excitation]\nsigm = 2.0\n",
        )
        .unwrap();
        let e = LimbicParams::from_file(&bad).unwrap_err().to_string();
        assert!(e.contains("basal_ganglia.field.kernel.excitation"), "{e}");
        let e = LimbicParams::from_file(&dir.join("none.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.toml"), "{e}");
        // the model: a known name, and timing the system refuses by key when it is unusable
        std::fs::write(&good, "[model]\nkind = \"mass\"\n").unwrap();
        let p = LimbicParams::from_file(&good).unwrap();
        assert_eq!(LimbicSystem::new(p).unwrap().model(), ModelKind::Mass);
        std::fs::write(&bad, "[model]\nkind = \"masses\"\n").unwrap();
        let e = LimbicParams::from_file(&bad).unwrap_err().to_string();
        assert!(e.contains("model.kind") && e.contains("masses"), "{e}");
        std::fs::write(&bad, "[model.mass]\ninhibitory = 0.0\n").unwrap();
        let p = LimbicParams::from_file(&bad).unwrap();
        let e = LimbicSystem::new(p).unwrap_err().to_string();
        assert!(e.contains("inhibitory"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_period_the_system_cannot_run_at_is_refused_by_its_key_with_the_allowed_values() {
        let allowed: Vec<u64> = allowed_periods_us().collect();
        assert_eq!(allowed, [100, 125, 200, 250, 500, 1000, 2000]);
        for us in allowed {
            let s = LimbicSystem::with_period(LimbicParams::default(), us).unwrap();
            assert_eq!(s.period_ms(), us as f32 / 1000.0);
        }
        for us in [0, 99, 300, 1500, 2500, 3000, 1_000_000] {
            let e = LimbicSystem::with_period(LimbicParams::default(), us)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(PERIOD_KEY)
                    && e.contains(&format!("{us} us"))
                    && e.contains("allowed: 100, 125, 200, 250, 500, 1000, 2000"),
                "{e}"
            );
        }
    }

    #[test]
    fn the_tick_counts_simulated_time_in_its_period() {
        let mut s = LimbicSystem::with_period(LimbicParams::default(), 500).unwrap();
        let mut t = s.step(s.period_ms());
        for _ in 1..2001 {
            t = s.step(s.period_ms());
        }
        assert_eq!((t.tick, t.time_ms), (2001, 1000.5));
    }

    #[test]
    fn invalid_events_are_refused_and_counted() {
        let mut s = LimbicSystem::new(LimbicParams::default()).unwrap();
        let bad = Event {
            response_time_s: f32::NAN,
            gesture_error: 1.0,
            correct: true,
        };
        assert!(!s.perceive(&bad));
        assert_eq!(s.events(), (0, 1));
        let t = s.step(1.0);
        assert_eq!(t.decision, None);
        assert_eq!(t.hippocampus.performance, 0.0);
    }
}
