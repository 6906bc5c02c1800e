//! The study's design (thesis 4.3.3): 16 children, 10 typically developing and 6 with ADHD,
//! each playing the four games under both conditions: the teacher giving the commands and
//! demonstrating while the robot observes (experiment 1, Table 4.2), then the robot giving
//! them and demonstrating (experiment 2, Table 4.3).
//!
//! A child is a seed: the world's scene under it (their looks, height and behaviour) is the same
//! in both conditions; their answers follow their group's figures for the condition.

use bica_perception_lab::play::ChildProfile;
use bica_scenario::plan::{Group, Plan, Role, TRIALS};
use bica_shm_types::task::Asker;

/// What is played.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudySettings {
    /// Typically developing children.
    pub normal: u32,
    /// Children with ADHD.
    pub adhd: u32,
    /// Trials per game (the embedded plan's games and time-outs otherwise).
    pub trials: u32,
    /// The first child's seed (the others follow it).
    pub seed: u64,
}

impl Default for StudySettings {
    /// The thesis's study: 10 + 6 children, 10 trials per game.
    fn default() -> Self {
        Self {
            normal: 10,
            adhd: 6,
            trials: 10,
            seed: 1,
        }
    }
}

/// Children a study may have.
pub const MAX_CHILDREN: u32 = 200;

/// Why a study cannot be played.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CohortError {
    /// No child, or too many.
    #[error("a study of 1 to {MAX_CHILDREN} children, not {0}")]
    Children(u32),
    /// Trials outside the plan's range.
    #[error("trials per game: {TRIALS:?}, not {0}")]
    Trials(u32),
}

/// One child.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Child {
    /// The pseudonymous id (`normal-01`, `adhd-01`, ...).
    pub participant: String,
    /// Their group.
    pub group: Group,
    /// The world's seed for them.
    pub seed: u64,
}

impl Child {
    /// The world's profile for the group.
    pub fn profile(&self) -> ChildProfile {
        match self.group {
            Group::Normal => ChildProfile::Normal,
            Group::Adhd => ChildProfile::Adhd,
        }
    }
}

/// One session: a child under a condition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionSpec {
    /// The child.
    pub child: Child,
    /// Who gives the commands.
    pub asker: Asker,
    /// The plan played.
    pub plan: Plan,
}

/// The study's sessions: each child under the teacher, then under the robot, the normal group
/// first.
pub fn sessions(s: &StudySettings) -> Result<Vec<SessionSpec>, CohortError> {
    let n = s.normal.saturating_add(s.adhd);
    if n == 0 || n > MAX_CHILDREN {
        return Err(CohortError::Children(n));
    }
    if !TRIALS.contains(&s.trials) {
        return Err(CohortError::Trials(s.trials));
    }
    let mut children = Vec::with_capacity(n as usize);
    for (group, count) in [(Group::Normal, s.normal), (Group::Adhd, s.adhd)] {
        for k in 1..=count {
            children.push(Child {
                participant: format!("{}-{k:02}", group.name()),
                group,
                seed: s.seed.wrapping_add(children.len() as u64),
            });
        }
    }
    let mut out = Vec::with_capacity(2 * children.len());
    for child in children {
        for asker in [Asker::Teacher, Asker::Robot] {
            let plan = plan(&child, asker, s.trials);
            out.push(SessionSpec {
                child: child.clone(),
                asker,
                plan,
            });
        }
    }
    Ok(out)
}

/// The embedded plan for `child` under `asker`, `trials` per game: under the teacher the robot
/// observes every game, under the robot it demonstrates them.
pub fn plan(child: &Child, asker: Asker, trials: u32) -> Plan {
    let mut plan = Plan::embedded();
    plan.participant = child.participant.clone();
    plan.group = child.group;
    plan.asker = asker;
    for g in &mut plan.games {
        g.trials = trials;
        g.role = match asker {
            Asker::Teacher => Role::Observer,
            Asker::Robot => Role::Demonstrator,
        };
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_study_is_16_children_under_both_conditions() {
        let s = sessions(&StudySettings::default()).unwrap();
        assert_eq!(s.len(), 32);
        let normal = s.iter().filter(|x| x.child.group == Group::Normal).count();
        assert_eq!(normal, 20);
        // one seed per child, the same under both conditions
        assert_eq!(s[0].child, s[1].child);
        assert_ne!(s[0].child.seed, s[2].child.seed);
        assert_eq!(
            (s[0].asker, s[0].plan.games[0].role),
            (Asker::Teacher, Role::Observer)
        );
        assert_eq!(
            (s[1].asker, s[1].plan.games[0].role),
            (Asker::Robot, Role::Demonstrator)
        );
        assert!(s.iter().all(|x| x.plan.trials() == 40));
        assert_eq!(s[31].child.participant, "adhd-06");
        // the plan reads back as itself: what the history keeps is a plan that loads
        let back = Plan::from_toml("study", &s[5].plan.to_toml()).unwrap();
        assert_eq!(back, s[5].plan);
    }

    #[test]
    fn a_study_of_nobody_or_of_no_trials_is_refused() {
        let none = StudySettings {
            normal: 0,
            adhd: 0,
            ..StudySettings::default()
        };
        assert_eq!(sessions(&none), Err(CohortError::Children(0)));
        let zero = StudySettings {
            trials: 0,
            ..StudySettings::default()
        };
        assert_eq!(sessions(&zero), Err(CohortError::Trials(0)));
    }
}
