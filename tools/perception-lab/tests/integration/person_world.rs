//! The person's recognition on the simulated child at play, on seeds the networks were not
//! trained on (they were on 1000-1015): the child's answers are recognised as what the child
//! did (or as time-outs), and the face's presence matches the world's truth frame by frame.

use bica_perception::gestures::model::PeopleModels;
use bica_perception_lab::play::ChildProfile;
use bica_perception_lab::scoring::{PlayScore, score_play};

#[test]
fn the_childs_answers_and_face_are_seen_on_new_seeds() {
    let models = PeopleModels::embedded().unwrap();
    let mut total = PlayScore::default();
    for profile in ChildProfile::BOTH {
        let s = score_play(7100, profile, 34.0, &models).unwrap();
        for o in &s.outcomes {
            eprintln!(
                "{}: asked {:?}, did {:?} after {:?} s, seen {:?} after {:.2} s (error {:.1})",
                profile.name(),
                o.answer.asked,
                o.performed,
                o.performed_after_s,
                o.answer.gesture,
                o.answer.response_time_s,
                o.answer.error
            );
        }
        total.add(&s);
    }
    // three requests a play
    assert_eq!(total.outcomes.len(), 6);
    let right = total.outcomes.iter().filter(|o| o.recognised()).count();
    // issue 14's 95% of answers: of 6, all
    assert_eq!(right, 6, "{right} of 6 answers recognised");
    for o in total.outcomes.iter().filter(|o| o.recognised()) {
        // a right answer is the asked gesture with a small error, a wrong one a large error
        if o.answer.correct {
            assert!(o.answer.error < 30.0, "{o:?}");
        } else if o.answer.gesture.is_some() {
            assert!(o.answer.error > 50.0, "{o:?}");
        }
        // perception's onset is where the movement began: near the truth's start, either
        // side (the evaluation's spread on seeds 5000-5005: -0.25 to +0.26 s)
        if let Some(t) = o.performed_after_s {
            assert!((o.answer.response_time_s - t).abs() < 0.5, "{o:?}");
        }
    }
    assert!(
        total.face_share() > 0.9,
        "face right in {:.3}",
        total.face_share()
    );
    assert!(
        total.held_share() > 0.85,
        "gestures right in {:.3}",
        total.held_share()
    );
}

/// The pipeline seeing a frame for the person only sees the same person as the whole pipeline,
/// frame by frame, and from the depth image alone (the colour image left black).
#[test]
fn seeing_for_the_person_only_sees_the_same_person() {
    use bica_perception::pipeline::Pipeline;
    use bica_perception::temporal::models::Models;
    use bica_perception_lab::play::{Play, PlaySettings, scene};
    let (models, people) = (
        Models::embedded().unwrap(),
        PeopleModels::embedded().unwrap(),
    );
    let mut whole = Pipeline::new(models.clone(), people.clone());
    let mut person = Pipeline::new(models, people);
    let mut play = Play::new(
        scene(7101, ChildProfile::Adhd).unwrap(),
        7101,
        PlaySettings::default(),
    )
    .unwrap();
    let mut seen = 0;
    let mut bare: Box<bica_shm_types::KinectFrame> = bytemuck::zeroed_box();
    for _ in 0..200 {
        let f = play.step();
        let a = whole.see(f.kinect).unwrap();
        bytemuck::bytes_of_mut(&mut *bare).copy_from_slice(bytemuck::bytes_of(f.kinect));
        bare.rgb.fill(0);
        bare.flags &= !bica_shm_types::kinect::flags::HAS_RGB;
        let b = person.see_person(&bare).unwrap();
        assert_eq!(a.person, b.person, "frame {}", f.index);
        assert_eq!(b.count, 0);
        seen += usize::from(b.person.is_some());
    }
    assert!(seen > 150, "a person in {seen} of 200 frames");
}
