//! How often a person does what is asked, how quickly, and how often their attention drifts:
//! thesis Tables 4.2 (commands from the teacher) and 4.3 (from the robot), per game.
//!
//! | game                 | teacher (4.2) | normal 4.2 | ADHD 4.2 | normal 4.3 | ADHD 4.3 |
//! |----------------------|---------------|------------|----------|------------|----------|
//! | peek-a-boo           | 10/10, 1.2 s  | 8/10, 1.4  | 5/10, 1.7| 9/10, 2.0  | 7/10, 2.1|
//! | stand-up sit-down    | 10/10, 1.8 s  | 7/10, 2.0  | 6/10, 2.4| 8/10, 2.2  | 6/10, 2.4|
//! | just imitate         | 10/10, 2.6 s  | 6/10, 2.8  | 4/10, 3.6| 6/10, 3.5  | 5/10, 3.9|
//! | learn our body       | 10/10, 3.4 s  | 5/10, 4.1  | 3/10, 5.4| 6/10, 4.0  | 4/10, 4.4|
//!
//! Table 4.3's teacher column is "N/A": the teacher profile uses Table 4.2's teacher row under
//! both conditions. The thesis gives means only; the response time (from the moment the person
//! learns of the request to the onset of their gesture) is drawn log-normal with the table's
//! mean and a coefficient of variation of 0.35 for children and 0.2 for the teacher (a choice:
//! children's reaction times are right-skewed and vary widely).

use bica_shm_types::task::{Asker, Game};
use rand::RngExt;
use rand_distr::{Distribution, LogNormal};

use crate::scene::Profile;

/// One cell of the tables: a game's success rate and mean response time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GameFigures {
    /// Probability of doing what is asked.
    pub success: f64,
    /// Mean response time (s).
    pub mean_response_s: f64,
}

/// Table 4.2 (commands from the teacher): per game in [`Game`] order, (teacher, normal, ADHD).
const TABLE_4_2: [[(f64, f64); 3]; 4] = [
    [(1.0, 1.2), (0.8, 1.4), (0.5, 1.7)],
    [(1.0, 1.8), (0.7, 2.0), (0.6, 2.4)],
    [(1.0, 2.6), (0.6, 2.8), (0.4, 3.6)],
    [(1.0, 3.4), (0.5, 4.1), (0.3, 5.4)],
];

/// Table 4.3 (commands from the robot), the teacher's column from Table 4.2.
const TABLE_4_3: [[(f64, f64); 3]; 4] = [
    [(1.0, 1.2), (0.9, 2.0), (0.7, 2.1)],
    [(1.0, 1.8), (0.8, 2.2), (0.6, 2.4)],
    [(1.0, 2.6), (0.6, 3.5), (0.5, 3.9)],
    [(1.0, 3.4), (0.6, 4.0), (0.4, 4.4)],
];

/// The figures for a game, a profile and who asks.
pub fn figures(profile: Profile, game: Game, asker: Asker) -> GameFigures {
    let table = match asker {
        Asker::Teacher => &TABLE_4_2,
        Asker::Robot => &TABLE_4_3,
    };
    let col = match profile {
        Profile::Teacher => 0,
        Profile::Normal => 1,
        Profile::Adhd => 2,
    };
    let (success, mean_response_s) = table[game as usize][col];
    GameFigures {
        success,
        mean_response_s,
    }
}

/// The response time's coefficient of variation.
pub fn response_cv(profile: Profile) -> f64 {
    match profile {
        Profile::Teacher => 0.2,
        _ => 0.35,
    }
}

/// How a profile's attention drifts between requests, and how it fails a request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    /// Distraction episodes per second while nothing is asked (a Poisson process).
    pub rate_hz: f64,
    /// An episode's length (s), uniform in this range.
    pub duration_s: (f64, f64),
    /// The chance an episode takes the person out of the camera's view (they walk off and
    /// come back).
    pub walk_off: f64,
    /// When a request fails: the chance it is a wrong gesture (else the person is distracted,
    /// doing nothing asked, until the request times out).
    pub wrong_gesture: f64,
}

/// The drift of a profile (a choice: the thesis reports that ADHD children's focused and
/// sustained attention is lower, not how often it drifts).
pub fn drift(profile: Profile) -> Drift {
    match profile {
        Profile::Teacher => Drift {
            rate_hz: 0.0,
            duration_s: (0.0, 0.0),
            walk_off: 0.0,
            wrong_gesture: 1.0,
        },
        Profile::Normal => Drift {
            rate_hz: 1.0 / 45.0,
            duration_s: (2.0, 5.0),
            walk_off: 0.1,
            wrong_gesture: 0.5,
        },
        Profile::Adhd => Drift {
            rate_hz: 1.0 / 15.0,
            duration_s: (3.0, 8.0),
            walk_off: 0.3,
            wrong_gesture: 0.35,
        },
    }
}

/// Draws a response time (s) for these figures.
pub fn draw_response_s<R: rand::Rng + ?Sized>(
    rng: &mut R,
    profile: Profile,
    f: &GameFigures,
) -> f64 {
    let cv = response_cv(profile);
    let sigma2 = (1.0 + cv * cv).ln();
    let mu = f.mean_response_s.ln() - sigma2 / 2.0;
    match LogNormal::new(mu, sigma2.sqrt()) {
        Ok(d) => d.sample(rng),
        Err(_) => f.mean_response_s,
    }
}

/// Whether this request succeeds.
pub fn draw_success<R: rand::Rng + ?Sized>(rng: &mut R, f: &GameFigures) -> bool {
    rng.random_bool(f.success.clamp(0.0, 1.0))
}
