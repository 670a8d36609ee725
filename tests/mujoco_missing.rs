//! Without the MuJoCo library the v5 tasks fail with a typed error naming the
//! set-up script (this test points `HIRL_MUJOCO_DIR` at an empty folder, in
//! its own process so the library is never loaded here).

use hirl::env::backends;
use hirl::env::tasks::mujoco;
use hirl::env::EnvError;

#[test]
fn v5_without_the_library_names_the_setup_script() {
    let empty = std::env::temp_dir().join(format!("hirl-no-mujoco-{}", std::process::id()));
    std::fs::create_dir_all(&empty).expect("temp dir");
    std::env::set_var("HIRL_MUJOCO_DIR", &empty);
    for r in mujoco::REGISTRATIONS {
        match r.make_unlimited() {
            Err(e @ EnvError::MujocoUnavailable { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("scripts/setup-mujoco.sh"), "{msg}");
                assert!(msg.contains(&empty.display().to_string()), "{msg}");
            }
            Err(e) => panic!("{}: unexpected error {e}", r.id),
            Ok(_) => panic!("{}: built without the library", r.id),
        }
    }
    assert!(backends::mujoco::available().is_err());
    std::fs::remove_dir_all(&empty).ok();
}
