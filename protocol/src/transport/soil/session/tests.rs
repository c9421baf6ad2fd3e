//! The session's rules, driven without shared memory. Each test states a
//! rule of `protocol/README.md` and checks the session's answer to it.

use super::*;

const RUN: u64 = 0x5eed;
const DT: f64 = 0.01;
const WHEELS: u32 = 2;

fn session() -> Session {
    Session::new(SessionConfig {
        run_id: RUN,
        window_length_s: Some(DT),
    })
}

/// The process of vehicle `id` in these tests.
fn peer(id: u32) -> Option<Peer> {
    Some(Peer(1000 + u128::from(id)))
}

const CONTROLLER: Option<Peer> = Some(Peer(1));

fn command(kind: u32, vehicle_id: u32) -> Control {
    Control::new(kind, RUN, vehicle_id)
}

fn attach_request(id: u32) -> Control {
    let mut c = command(control_kind::ATTACH, id);
    c.n_wheels = WHEELS;
    c
}

/// Checks `c` from `from` and, if accepted, carries it out as a soil that
/// answers OK; returns the windows made void.
fn run(s: &mut Session, c: &Control, from: Option<Peer>) -> Result<Vec<u32>, Refusal> {
    s.check_control(c, from)?;
    Ok(s.apply_control(c, from, None))
}

fn attach(s: &mut Session, id: u32) {
    run(s, &attach_request(id), peer(id)).expect("attach");
}

fn header(id: u32, k: u64) -> WindowHeader {
    WindowHeader {
        run_id: RUN,
        pass_index: 0,
        vehicle_id: id,
        window_index: k,
        window_start_s: k as f64 * DT,
        window_length_s: DT,
    }
}

fn send(s: &mut Session, id: u32, k: u64) -> Result<Accepted, Refusal> {
    s.check_window(&header(id, k), WHEELS, peer(id))
}

/// Answers `round` with OK for every vehicle.
fn answer_ok(s: &mut Session, round: &Round) -> Vec<u32> {
    let answers: Vec<(u32, bool)> = round.vehicles.iter().map(|&v| (v, true)).collect();
    s.round_answered(round.index, &answers)
}

/// A session with vehicles `ids` attached, in that order.
fn attached(ids: &[u32]) -> Session {
    let mut s = session();
    for &id in ids {
        attach(&mut s, id);
    }
    s
}

/// Vehicle `id`, alone in `s`, sends windows `0..n`, each answered OK.
fn serve_alone(s: &mut Session, id: u32, n: u64) {
    for k in 0..n {
        send(s, id, k).unwrap();
        let round = s.take_round().unwrap();
        answer_ok(s, &round);
    }
}

/// Vehicle 1 attached alone and its window 0 taken as a round, not yet
/// answered.
fn one_vehicle_at_round_0() -> (Session, Round) {
    let mut s = attached(&[1]);
    send(&mut s, 1, 0).unwrap();
    let round = s.take_round().unwrap();
    (s, round)
}

/// Vehicles 1 and 2 attached, both windows 0 sent and taken as a round,
/// not yet answered.
fn two_vehicles_at_round_0() -> (Session, Round) {
    let mut s = attached(&[1, 2]);
    for id in [1, 2] {
        send(&mut s, id, 0).unwrap();
    }
    let round = s.take_round().unwrap();
    (s, round)
}

fn status_of<T: std::fmt::Debug>(r: Result<T, Refusal>) -> u32 {
    r.expect_err("a refusal").status
}

#[test]
fn a_window_before_attach_is_refused() {
    let mut s = session();
    let e = send(&mut s, 3, 0).unwrap_err();
    assert_eq!(e.status, status::NOT_ATTACHED);
    assert_eq!(e.message, "vehicle 3 is not attached");
    assert_eq!(s.take_round(), None);
}

#[test]
fn attach_then_detach() {
    let mut s = attached(&[3]);
    let m = s.member(3).expect("attached");
    assert_eq!(
        (m.next_window_index, m.n_wheels, m.peer),
        (0, WHEELS, Peer(1003))
    );
    assert_eq!(s.attached_vehicles(), vec![3]);
    // Only the attaching process may detach it.
    let detach = command(control_kind::DETACH, 3);
    assert_eq!(
        status_of(run(&mut s, &detach, peer(4))),
        status::NOT_ATTACHED
    );
    assert_eq!(run(&mut s, &detach, peer(3)), Ok(vec![]));
    assert!(s.attached_vehicles().is_empty());
    // Detaching again: not attached.
    assert_eq!(
        status_of(run(&mut s, &detach, peer(3))),
        status::NOT_ATTACHED
    );
    // Attaching again after the detach starts again at window 0.
    attach(&mut s, 3);
    assert_eq!(send(&mut s, 3, 0), Ok(Accepted::First));
}

#[test]
fn a_double_attach_is_refused_whoever_sends_it() {
    let mut s = attached(&[3]);
    let again = run(&mut s, &attach_request(3), peer(3)).unwrap_err();
    assert_eq!(again.status, status::ALREADY_ATTACHED);
    assert!(
        again.message.contains("already attached for pass 0"),
        "{again}"
    );
    let other = run(&mut s, &attach_request(3), peer(4)).unwrap_err();
    assert_eq!(other.status, status::ALREADY_ATTACHED);
    assert!(other.message.contains("another client"), "{other}");
    // The first attach stands.
    assert_eq!(s.member(3).map(|m| m.peer), Some(Peer(1003)));
}

#[test]
fn attach_fields_are_checked() {
    let mut s = session();
    let mut c = attach_request(3);
    c.n_wheels = 0;
    assert_eq!(status_of(run(&mut s, &c, peer(3))), status::BAD_REQUEST);
    c.n_wheels = MAX_WHEELS as u32 + 1;
    assert_eq!(status_of(run(&mut s, &c, peer(3))), status::BAD_REQUEST);
    // The controller id cannot attach; an unknown sender cannot either.
    let c = attach_request(CONTROLLER_ID);
    assert_eq!(status_of(run(&mut s, &c, CONTROLLER)), status::BAD_REQUEST);
    assert_eq!(
        status_of(run(&mut s, &attach_request(3), None)),
        status::BAD_REQUEST
    );
    assert!(s.attached_vehicles().is_empty());
}

#[test]
fn a_window_completes_only_when_every_attached_vehicle_has_sent_it() {
    let mut s = attached(&[1, 2]);
    assert_eq!(send(&mut s, 2, 0), Ok(Accepted::First));
    assert_eq!(s.take_round(), None, "vehicle 1 has not sent window 0");
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::First));
    let round = s.take_round().expect("complete");
    assert_eq!(
        round,
        Round {
            index: 0,
            vehicles: vec![1, 2]
        }
    );
    // Taken once only.
    assert_eq!(s.take_round(), None);
    assert_eq!(answer_ok(&mut s, &round), Vec::<u32>::new());
    assert_eq!(s.soil_window(), 1);
    for id in [1, 2] {
        let m = s.member(id).unwrap();
        assert_eq!((m.next_window_index, m.windows_served), (1, 1));
    }
    // Window 1 of one vehicle alone is not soil window 1.
    send(&mut s, 1, 1).unwrap();
    assert_eq!(s.take_round(), None);
}

#[test]
fn a_vehicle_attaching_later_joins_at_the_soil_window() {
    let mut s = attached(&[1]);
    serve_alone(&mut s, 1, 3);
    attach(&mut s, 2);
    // Its window 0 goes with vehicle 1's window 3 into soil window 3.
    send(&mut s, 1, 3).unwrap();
    assert_eq!(s.take_round(), None);
    send(&mut s, 2, 0).unwrap();
    assert_eq!(s.take_round().map(|r| r.index), Some(3));
}

#[test]
fn out_of_order_stale_and_duplicate_windows() {
    let mut s = attached(&[1]);
    // Ahead of the next index.
    let e = send(&mut s, 1, 2).unwrap_err();
    assert_eq!(e.status, status::OUT_OF_ORDER);
    assert_eq!(e.message, "window index 2 but 0 expected");
    // The same window twice before its round: the copy replaces it.
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::First));
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::Resent));
    let round = s.take_round().unwrap();
    answer_ok(&mut s, &round);
    // Once answered, the window is stale.
    let e = send(&mut s, 1, 0).unwrap_err();
    assert_eq!(e.status, status::OUT_OF_ORDER);
    assert_eq!(e.message, "window index 0 already answered, 1 expected");
    // A refused window changes nothing: the next one is still 1.
    assert_eq!(send(&mut s, 1, 1), Ok(Accepted::First));
}

#[test]
fn a_window_resent_while_its_round_is_computed_is_void_once_answered() {
    let (mut s, round) = one_vehicle_at_round_0();
    // The vehicle gave up waiting and sent window 0 again.
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::Resent));
    assert_eq!(answer_ok(&mut s, &round), vec![1]);
    assert_eq!(s.member(1).unwrap().next_window_index, 1);
    assert_eq!(s.take_round(), None);
}

#[test]
fn a_failed_round_advances_nothing() {
    let (mut s, round) = one_vehicle_at_round_0();
    assert!(s.round_answered(round.index, &[(1, false)]).is_empty());
    assert_eq!(s.soil_window(), 0);
    assert_eq!(s.member(1).unwrap().next_window_index, 0);
    // The same window may come again.
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::First));
}

#[test]
fn window_fields_are_checked_against_the_attach_and_the_soil() {
    let mut s = attached(&[1]);
    // Another process than the one that attached vehicle 1.
    let e = s.check_window(&header(1, 0), WHEELS, peer(2)).unwrap_err();
    assert_eq!(e.status, status::NOT_ATTACHED);
    // Another run.
    let mut h = header(1, 0);
    h.run_id = RUN + 1;
    assert_eq!(
        status_of(s.check_window(&h, WHEELS, peer(1))),
        status::RUN_MISMATCH
    );
    // Another pass or wheel count than at attach.
    let mut h = header(1, 0);
    h.pass_index = 4;
    assert_eq!(
        status_of(s.check_window(&h, WHEELS, peer(1))),
        status::BAD_REQUEST
    );
    assert_eq!(
        status_of(s.check_window(&header(1, 0), WHEELS + 1, peer(1))),
        status::BAD_REQUEST
    );
    // Times that are not finite, or a length that is not positive.
    for (start, length) in [(f64::NAN, DT), (0.0, 0.0), (0.0, -DT), (0.0, f64::INFINITY)] {
        let mut h = header(1, 0);
        h.window_start_s = start;
        h.window_length_s = length;
        assert_eq!(
            status_of(s.check_window(&h, WHEELS, peer(1))),
            status::BAD_REQUEST,
            "start {start} length {length}"
        );
    }
    assert_eq!(send(&mut s, 1, 0), Ok(Accepted::First));
}

#[test]
fn a_window_length_other_than_the_soils_is_refused_with_both_lengths() {
    let mut s = attached(&[1]);
    let mut h = header(1, 0);
    h.window_length_s = 2.0 * DT;
    let e = s.check_window(&h, WHEELS, peer(1)).unwrap_err();
    assert_eq!(e.status, status::BAD_REQUEST);
    assert_eq!(e.message, "window length 0.02 s, the soil's is 0.01 s");
    // Within the tolerance it is the soil's length.
    h.window_length_s = DT * (1.0 + 0.5 * WINDOW_LENGTH_TOLERANCE);
    assert_eq!(s.check_window(&h, WHEELS, peer(1)), Ok(Accepted::First));

    // Stated at attach: refused at once; 0 states none.
    let mut c = attach_request(2);
    c.window_length_s = 2.0 * DT;
    let e = run(&mut s, &c, peer(2)).unwrap_err();
    assert_eq!(e.status, status::BAD_REQUEST);
    assert_eq!(
        e.message,
        "window length 0.02 s at attach, the soil's is 0.01 s"
    );
    c.window_length_s = DT;
    assert!(run(&mut s, &c, peer(2)).is_ok());

    // A soil without a length of its own takes any positive length.
    let mut free = Session::new(SessionConfig {
        run_id: RUN,
        window_length_s: None,
    });
    attach(&mut free, 1);
    let mut h = header(1, 0);
    h.window_length_s = 0.123;
    assert_eq!(free.check_window(&h, WHEELS, peer(1)), Ok(Accepted::First));
}

#[test]
fn reset_to_rest_waits_for_the_expected_vehicles() {
    let mut s = session();
    let mut reset = command(control_kind::RESET_TO_REST, CONTROLLER_ID);
    reset.expected_vehicles = 2;
    assert_eq!(run(&mut s, &reset, CONTROLLER), Ok(vec![]));
    assert_eq!(s.expected_vehicles(), 2);
    attach(&mut s, 1);
    send(&mut s, 1, 0).unwrap();
    // Vehicle 2 has not attached yet: without the barrier vehicle 1 would
    // run ahead alone.
    assert_eq!(s.take_round(), None);
    attach(&mut s, 2);
    assert_eq!(s.take_round(), None);
    send(&mut s, 2, 0).unwrap();
    let round = s.take_round().unwrap();
    assert_eq!(round.vehicles, vec![1, 2]);
    // Released by the first round: a vehicle may leave.
    assert_eq!(s.expected_vehicles(), 0);
    answer_ok(&mut s, &round);
    run(&mut s, &command(control_kind::DETACH, 2), peer(2)).unwrap();
    send(&mut s, 1, 1).unwrap();
    assert_eq!(s.take_round().map(|r| r.index), Some(1));
}

#[test]
fn reset_to_rest_restarts_the_soil_window_and_voids_sent_windows() {
    let (mut s, round) = two_vehicles_at_round_0();
    answer_ok(&mut s, &round);
    send(&mut s, 1, 1).unwrap();
    let reset = command(control_kind::RESET_TO_REST, CONTROLLER_ID);
    assert_eq!(run(&mut s, &reset, CONTROLLER), Ok(vec![1]));
    assert_eq!((s.soil_window(), s.expected_vehicles()), (0, 0));
    // The vehicles stay attached with their numbering.
    assert_eq!(s.attached_vehicles(), vec![1, 2]);
    assert_eq!(s.take_round(), None);
    for id in [1, 2] {
        assert_eq!(send(&mut s, id, 1), Ok(Accepted::First));
    }
    assert_eq!(s.take_round().map(|r| r.index), Some(0));
}

#[test]
fn a_round_from_before_a_reset_is_ignored() {
    let mut s = attached(&[1]);
    serve_alone(&mut s, 1, 2);
    send(&mut s, 1, 2).unwrap();
    let old = s.take_round().unwrap();
    assert_eq!(old.index, 2);
    run(
        &mut s,
        &command(control_kind::RESET_TO_REST, CONTROLLER_ID),
        CONTROLLER,
    )
    .unwrap();
    answer_ok(&mut s, &old);
    assert_eq!(s.soil_window(), 0);
    assert_eq!(s.member(1).unwrap().next_window_index, 2);
}

#[test]
fn the_barrier_holds_a_continuing_pass_without_reset() {
    let mut s = attached(&[1]);
    serve_alone(&mut s, 1, 1);
    run(&mut s, &command(control_kind::DETACH, 1), peer(1)).unwrap();

    let mut arm = command(control_kind::ARM_BARRIER, CONTROLLER_ID);
    arm.pass_index = 1;
    arm.expected_vehicles = 2;
    assert_eq!(run(&mut s, &arm, CONTROLLER), Ok(vec![]));
    // The ground goes on: the soil window is not reset.
    assert_eq!((s.soil_window(), s.expected_vehicles()), (1, 2));
    attach(&mut s, 5);
    send(&mut s, 5, 0).unwrap();
    assert_eq!(s.take_round(), None);
    attach(&mut s, 6);
    send(&mut s, 6, 0).unwrap();
    assert_eq!(
        s.take_round(),
        Some(Round {
            index: 1,
            vehicles: vec![5, 6]
        })
    );
}

#[test]
fn expected_vehicles_beyond_the_soils_clients_is_refused() {
    let mut s = session();
    for kind in [control_kind::RESET_TO_REST, control_kind::ARM_BARRIER] {
        let mut c = command(kind, CONTROLLER_ID);
        c.expected_vehicles = MAX_VEHICLES as u32 + 1;
        let e = run(&mut s, &c, CONTROLLER).unwrap_err();
        assert_eq!(e.status, status::BAD_REQUEST);
        assert!(e.message.contains("expected_vehicles 33"), "{e}");
    }
    assert_eq!(s.expected_vehicles(), 0);
}

#[test]
fn a_vehicle_dying_mid_window_frees_the_others() {
    let mut s = attached(&[1, 2]);
    send(&mut s, 1, 0).unwrap();
    assert_eq!(s.take_round(), None);
    // Vehicle 2's process is gone before it sent window 0.
    let gone = s.forget_dead(|p| Some(p) != peer(2));
    assert_eq!(
        gone,
        vec![Departed {
            vehicle_id: 2,
            peer: Peer(1002),
            pass_index: 0,
            pid: None,
            windows_served: 0,
        }]
    );
    assert_eq!(s.take_round().map(|r| r.vehicles), Some(vec![1]));
    // The same id may attach again from a new process.
    let mut c = attach_request(2);
    c.pass_index = 0;
    assert!(run(&mut s, &c, Some(Peer(77))).is_ok());
}

#[test]
fn a_vehicle_dying_while_its_round_is_computed_is_forgotten() {
    let (mut s, round) = two_vehicles_at_round_0();
    s.forget_dead(|p| Some(p) != peer(2));
    // The answer to the dead vehicle is ignored; the soil window counts.
    answer_ok(&mut s, &round);
    assert_eq!(s.soil_window(), 1);
    assert_eq!(s.attached_vehicles(), vec![1]);
}

#[test]
fn a_detach_mid_pass_frees_the_others_and_voids_its_window() {
    let (mut s, round) = two_vehicles_at_round_0();
    answer_ok(&mut s, &round);
    send(&mut s, 2, 1).unwrap();
    // Vehicle 2 leaves with window 1 sent: that window is void.
    assert_eq!(
        run(&mut s, &command(control_kind::DETACH, 2), peer(2)),
        Ok(vec![2])
    );
    assert_eq!(s.take_round(), None, "vehicle 1 has not sent window 1");
    send(&mut s, 1, 1).unwrap();
    assert_eq!(s.take_round().map(|r| r.vehicles), Some(vec![1]));
}

#[test]
fn a_second_controller_is_refused_until_the_first_is_gone() {
    let mut s = session();
    let ping = command(control_kind::PING, CONTROLLER_ID);
    assert!(run(&mut s, &ping, CONTROLLER).is_ok());
    assert_eq!(s.controller(), CONTROLLER);
    let e = run(&mut s, &ping, Some(Peer(2))).unwrap_err();
    assert_eq!(e.status, status::ALREADY_ATTACHED);
    assert!(
        e.message.contains("another live process is the controller"),
        "{e}"
    );
    // Vehicles may still send soil-wide commands under their own ids.
    attach(&mut s, 4);
    assert!(run(&mut s, &command(control_kind::PING, 4), peer(4)).is_ok());
    // Once the first controller's process is gone, another may take over.
    s.forget_dead(|p| Some(p) != CONTROLLER);
    assert_eq!(s.controller(), None);
    assert!(run(&mut s, &ping, Some(Peer(2))).is_ok());
    assert_eq!(s.controller(), Some(Peer(2)));
}

#[test]
fn the_protocol_version_is_checked_first_then_the_run() {
    let mut s = session();
    let mut c = attach_request(1);
    c.protocol_version = PROTOCOL_VERSION + 1;
    c.run_id = RUN + 1;
    let e = run(&mut s, &c, peer(1)).unwrap_err();
    assert_eq!(e.status, status::VERSION_MISMATCH);
    assert_eq!(
        e.message,
        format!(
            "protocol version mismatch: soil speaks v{PROTOCOL_VERSION}, request has v{}",
            PROTOCOL_VERSION + 1
        )
    );
    c.protocol_version = PROTOCOL_VERSION;
    assert_eq!(status_of(run(&mut s, &c, peer(1))), status::RUN_MISMATCH);
    // Version 1 (value_f64 shared by the commands) is refused as well.
    c.run_id = RUN;
    c.protocol_version = 1;
    assert_eq!(
        status_of(run(&mut s, &c, peer(1))),
        status::VERSION_MISMATCH
    );
    assert!(s.attached_vehicles().is_empty());
}

#[test]
fn run_on_arguments_and_unknown_kinds_are_refused() {
    let mut s = session();
    let mut c = command(control_kind::RUN_ON, CONTROLLER_ID);
    c.run_on_mode = run_on_mode::UNTIL_TIME;
    c.until_s = f64::NAN;
    assert_eq!(status_of(run(&mut s, &c, CONTROLLER)), status::BAD_REQUEST);
    c.run_on_mode = run_on_mode::UNTIL_DECAYED;
    c.until_s = 1.0;
    c.decay_threshold_m_s = -1.0;
    assert_eq!(status_of(run(&mut s, &c, CONTROLLER)), status::BAD_REQUEST);
    c.decay_threshold_m_s = 1e-6;
    assert!(run(&mut s, &c, CONTROLLER).is_ok());
    c.run_on_mode = 7;
    assert_eq!(status_of(run(&mut s, &c, CONTROLLER)), status::BAD_REQUEST);
    let c = command(99, CONTROLLER_ID);
    assert_eq!(status_of(run(&mut s, &c, CONTROLLER)), status::UNKNOWN_KIND);
}

#[test]
fn after_shutdown_only_ping_and_shutdown_are_taken() {
    let mut s = attached(&[1]);
    run(
        &mut s,
        &command(control_kind::SHUTDOWN, CONTROLLER_ID),
        CONTROLLER,
    )
    .unwrap();
    assert!(s.shutdown_requested());
    assert_eq!(status_of(send(&mut s, 1, 0)), status::SHUTTING_DOWN);
    assert_eq!(
        status_of(run(&mut s, &attach_request(2), peer(2))),
        status::SHUTTING_DOWN
    );
    for kind in [control_kind::PING, control_kind::SHUTDOWN] {
        assert!(run(&mut s, &command(kind, CONTROLLER_ID), CONTROLLER).is_ok());
    }
}

/// Arbitrary sequences of requests, valid or not, from vehicles that come,
/// go and die: the session never panics, and every round it hands out
/// holds each attached vehicle once.
#[test]
fn arbitrary_sequences_never_break_the_rules() {
    // A fixed linear congruential generator: reproducible without a crate.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move |n: u64| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) % n
    };
    let mut s = session();
    let mut rounds = 0;
    for _ in 0..20_000 {
        let id = 1 + next(4) as u32;
        let from = if next(10) == 0 {
            peer(id + 1)
        } else {
            peer(id)
        };
        match next(9) {
            0 => {
                let _ = run(&mut s, &attach_request(id), from);
            }
            1 => {
                let _ = run(&mut s, &command(control_kind::DETACH, id), from);
            }
            2 if next(20) == 0 => {
                let mut c = command(control_kind::RESET_TO_REST, CONTROLLER_ID);
                c.expected_vehicles = next(4) as u32;
                let _ = run(&mut s, &c, CONTROLLER);
            }
            3 if next(10) == 0 => {
                s.forget_dead(|p| Some(p) != peer(id));
            }
            _ => {
                let expected = s.member(id).map_or(0, |m| m.next_window_index);
                let k = match next(6) {
                    0 => expected.saturating_sub(1),
                    1 => expected + 1,
                    _ => expected,
                };
                let _ = s.check_window(&header(id, k), WHEELS, from);
            }
        }
        if let Some(round) = s.take_round() {
            rounds += 1;
            assert_eq!(round.vehicles, s.attached_vehicles());
            assert_eq!(round.index, s.soil_window());
            let answers: Vec<(u32, bool)> =
                round.vehicles.iter().map(|&v| (v, next(50) != 0)).collect();
            s.round_answered(round.index, &answers);
        }
    }
    assert!(
        rounds > 100,
        "only {rounds} rounds: the sequence exercises too little"
    );
}
