//! The errors agents raise when built for an environment they cannot act
//! in, or asked to fit concepts they do not have: each a named variant
//! carrying what was given, with a message that says what is needed.

use hirl::agent::a2c::{A2c, A2cParams};
use hirl::agent::dqn::{Dqn, DqnParams, HiDqnParams};
use hirl::agent::hi_discrete::HiDiscreteParams;
use hirl::agent::ppo::{HiPpoParams, Ppo, PpoParams};
use hirl::agent::sac::{Sac, SacParams};
use hirl::agent::{AgentError, Learner};
use hirl::config::ParamGuard;
use hirl::env::Space;

fn pendulum_actions() -> Space {
    Space::Box {
        low: vec![-2.0],
        high: vec![2.0],
    }
}

#[test]
fn hi_ppo_refuses_a_box_action_space_and_names_it() {
    let p = PpoParams {
        hi: Some(HiPpoParams::default()),
        ..PpoParams::default()
    };
    let e = Ppo::new(p.check().unwrap(), &[3], &pendulum_actions(), 1000, 1)
        .err()
        .expect("HI-PPO on a Box action space must fail");
    let msg = e.to_string();
    match e {
        AgentError::UnsupportedActionSpace { agent, needed, got } => {
            assert!(agent.starts_with("HI-PPO"), "{agent}");
            assert_eq!(needed, "a Discrete");
            assert_eq!(got, pendulum_actions().to_string());
        }
        other => panic!("expected UnsupportedActionSpace, got {other:?}"),
    }
    assert!(
        msg.contains("paper section 5.2") && msg.contains("Box("),
        "{msg}"
    );
    // Plain PPO takes the same space.
    assert!(Ppo::new(
        PpoParams::default().check().unwrap(),
        &[3],
        &pendulum_actions(),
        1000,
        1
    )
    .is_ok());
}

#[test]
fn sac_refuses_a_discrete_or_unbounded_action_space() {
    let unbounded = Space::Box {
        low: vec![f32::NEG_INFINITY],
        high: vec![f32::INFINITY],
    };
    for space in [Space::Discrete { n: 2 }, unbounded] {
        match Sac::new(SacParams::default().check().unwrap(), 3, &space, 1).err() {
            Some(AgentError::UnsupportedActionSpace { needed, got, .. }) => {
                assert_eq!(needed, "a bounded Box");
                assert_eq!(got, space.to_string());
            }
            other => panic!("{space}: expected UnsupportedActionSpace, got {other:?}"),
        }
    }
}

#[test]
fn an_observation_neither_vector_nor_image_is_refused_with_its_shape() {
    for shape in [vec![4, 5], vec![84, 84, 9], vec![2, 3, 4, 5]] {
        match Dqn::new(DqnParams::default().check().unwrap(), &shape, 2, 1000, 1).err() {
            Some(e @ AgentError::UnsupportedObservationShape { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(&format!("{shape:?}")), "{msg}");
                assert!(msg.contains("at most 4 channels"), "{msg}");
            }
            other => panic!("{shape:?}: expected UnsupportedObservationShape, got {other:?}"),
        }
    }
    assert!(Dqn::new(DqnParams::default().check().unwrap(), &[4], 2, 1000, 1).is_ok());
}

#[test]
fn fitting_concepts_needs_an_hi_agent() {
    let states: Vec<f32> = (0..40).map(|i| (i as f32 * 0.37).sin()).collect();
    let mut dqn = Dqn::new(DqnParams::default().check().unwrap(), &[4], 2, 1000, 1).unwrap();
    match dqn.fit_concepts(&states) {
        Err(AgentError::NoConcepts { agent }) => assert_eq!(agent, "DQN without HI"),
        other => panic!("expected NoConcepts, got {other:?}"),
    }
    let discrete = Space::Discrete { n: 2 };
    let mut a2c = A2c::new(A2cParams::default().check().unwrap(), 4, &discrete, 1).unwrap();
    let e = a2c.fit_concepts(&states).unwrap_err();
    assert!(matches!(e, AgentError::NoConcepts { .. }), "{e:?}");
    assert!(
        e.to_string().contains("hi-dqn, hi-ppo, hi-sac, hi-td3"),
        "{e}"
    );
    let hi = HiDqnParams::default();
    let hi = DqnParams {
        hi: Some(HiDqnParams {
            concepts: HiDiscreteParams {
                n_concepts: 3,
                concept_warmup: 3,
                ..hi.concepts
            },
            ..hi
        }),
        ..DqnParams::default()
    };
    let mut hi_dqn = Dqn::new(hi.check().unwrap(), &[4], 2, 1000, 1).unwrap();
    hi_dqn.fit_concepts(&states).unwrap();
}
