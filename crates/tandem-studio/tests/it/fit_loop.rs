//! The loop closes: 40 episodes played through the API by the scripted model human (the
//! robot's own model of a person, rationality 2 on `paper`), exported, read back as `tandem
//! fit` reads traces (`tandem_io::read_traces`) and fitted as it fits them: the fit is a
//! Boltzmann type whose rationality is within three standard errors of the truth, the
//! tolerance of the fitter's own recovery test.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::HumanKind;
use tandem_humans::fit::{FitConfig, FitKind, fit};
use tandem_io::{Limits, read_traces};
use tandem_model::HumanModelParams;

use crate::common::{Server, domain, join, play_episode, scratch_dir};

#[test]
fn an_export_of_40_episodes_by_the_model_human_gives_back_its_rationality() {
    let dir = scratch_dir("fit-loop");
    let server = Server::start(
        "title = \"fit loop\"\nepisodes = 10\nrate_limit = 10000\n\n[[conditions]]\n\
         name = \"qmdp\"\nscenario = \"paper\"\nrobot = \"qmdp\"\n",
        &dir,
    );
    // Four participants at once (their commits share transactions), ten episodes each.
    std::thread::scope(|scope| {
        for p in 0..4u64 {
            let server = &server;
            scope.spawn(move || {
                let d = domain("paper");
                let mut c = server.client();
                let (session, joined) = join(&mut c, &format!("model-{p}"));
                let mut state = joined["state"].clone();
                let mut rng = ChaCha8Rng::seed_from_u64(100 + p);
                for _ in 0..10 {
                    let mut human = HumanKind::Model.build();
                    play_episode(&mut c, &session, &d, &mut *human, &mut rng, &state);
                    state =
                        c.get(&format!("/api/sessions/{session}")).unwrap().json()["state"].clone();
                }
                assert_eq!(state["finished"], serde_json::json!(true));
            });
        }
    });
    let export = server.admin().get("/admin/export").unwrap();
    assert_eq!(export.status, 200);
    let file = dir.join("study.jsonl");
    std::fs::write(&file, &export.body).unwrap();
    let d = domain("paper");
    let episodes = read_traces(&[&file], &d, &Limits::default()).unwrap();
    assert_eq!(episodes.len(), 40);
    let kinds = vec![FitKind::Boltzmann, FitKind::ClosestFirst, FitKind::Random];
    let f = fit(&d, &episodes, &FitConfig::new(1, kinds)).unwrap();
    let t = &f.types[0];
    assert_eq!(t.kind, FitKind::Boltzmann, "{:?}", f.candidates);
    let beta = t
        .parameters
        .iter()
        .find(|p| p.name == "rationality")
        .unwrap();
    let truth = HumanModelParams::PAPER.rationality;
    assert!(
        (beta.value - truth).abs() <= 3.0 * beta.std_error,
        "rationality {} ± {} for {truth} ({} moves)",
        beta.value,
        beta.std_error,
        f.moves
    );
}
