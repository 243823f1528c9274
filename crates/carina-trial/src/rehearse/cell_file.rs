//! The `cell.toml` a rehearsal serves: the fake controllers' addresses, the scene's arms,
//! cautery, planner and supervisor, and the calibration a team would have measured (the
//! sim's estimated one, errors and all).

use carina_core::Pose;
use carina_core::scene::{Scene, SupervisorPolicy};
use carina_sim::Calibration;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::path::Path;

/// The controller endpoints of one arm, as the rehearsal bound them.
#[derive(Debug, Clone, Copy)]
pub struct Endpoints {
    /// RTDE.
    pub rtde: SocketAddr,
    /// Dashboard.
    pub dashboard: SocketAddr,
    /// Script (secondary interface).
    pub script: SocketAddr,
    /// Primary interface.
    pub primary: SocketAddr,
}

/// Where the rehearsal's pieces are, for the cell file.
pub struct CellFileParts<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The calibration a team would use (the sim's estimated one).
    pub calibration: &'a Calibration,
    /// The UR10e's controller.
    pub ur10e: Endpoints,
    /// The UR5's controller.
    pub ur5: Endpoints,
    /// The capture folder the rehearsal writes into.
    pub camera_dir: &'a Path,
    /// The file the trigger command creates (the rehearsal renders a capture when it appears).
    pub trigger_file: &'a Path,
    /// The file the gripper command writes the stage's new position into (the rehearsal
    /// moves the sim's gripper there and removes it; a refusal leaves [`gripper_error_file`]).
    pub gripper_request: &'a Path,
    /// The UR10e digital output that keys the cautery.
    pub cautery_output: u8,
    /// The gripper's travel (m).
    pub gripper_travel_m: f64,
    /// The control program's watchdog and the host's state timeout (ms).
    pub timeout_ms: u64,
    /// `world_from_gripper_base` (a team measures it when placing the gripper).
    pub world_from_gripper_base: Pose,
    /// Where the jaws hold the tumor (trachea-frame x of the grip point, m), as measured.
    pub grip_x_m: f64,
}

/// Where the rehearsal leaves its reason when it refuses a gripper move.
pub fn gripper_error_file(request: &Path) -> std::path::PathBuf {
    let mut name = request.file_name().unwrap_or_default().to_os_string();
    name.push(".error");
    request.with_file_name(name)
}

/// The gripper command of the served cell file: `sh` writes the new position into
/// `request` (atomically, by rename), waits until the rehearsal has removed it, and fails
/// with the rehearsal's reason if it left one.
fn gripper_command(request: &Path) -> Vec<String> {
    let f = request.display();
    let e = gripper_error_file(request);
    let e = e.display();
    let script = format!(
        "printf '%s' \"$1\" > '{f}.tmp' && mv '{f}.tmp' '{f}' && \
         while [ -e '{f}' ]; do sleep 0.01; done; \
         if [ -e '{e}' ]; then cat '{e}' >&2; rm -f '{e}'; exit 1; fi"
    );
    ["sh", "-c", &script, "rehearsal-gripper", "{retraction_m}"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn pose(p: &Pose) -> String {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    format!(
        "{{ xyz_m = [{:?}, {:?}, {:?}], rpy_rad = [{r:?}, {pi:?}, {y:?}] }}",
        t.x, t.y, t.z
    )
}

fn joints(q: &[f64; 6]) -> String {
    let v: Vec<String> = q.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", v.join(", "))
}

fn robot(out: &mut String, name: &str, e: &Endpoints, base: &Pose, home: &[f64; 6]) {
    let _ = write!(
        out,
        "[robots.{name}]\nhost = \"{}\"\nrtde_port = {}\ndashboard_port = {}\nscript_port = {}\n\
         primary_port = {}\ncalibration = \"controller\"\nbase = {}\nhome_q_rad = {}\n\n",
        e.rtde.ip(),
        e.rtde.port(),
        e.dashboard.port(),
        e.script.port(),
        e.primary.port(),
        pose(base),
        joints(home)
    );
}

/// The cell file's text.
pub fn cell_toml(p: &CellFileParts<'_>) -> Result<String, toml::ser::Error> {
    let s = p.scene;
    let c = p.calibration;
    let mut out = format!(
        "# Served by `carina rehearse {}`: two fake UR controllers on loopback whose motion the\n\
         # simulated cell executes. Calibrations are the sim's estimated ones (what a team\n\
         # measures), injected errors and all.\n\n",
        s.source.display()
    );
    robot(
        &mut out,
        "ur10e",
        &p.ur10e,
        &c.world_from_ur10e_base,
        &s.robots.ur10e.home_q_rad,
    );
    robot(
        &mut out,
        "ur5",
        &p.ur5,
        &c.world_from_ur5_base,
        &s.robots.ur5.home_q_rad,
    );
    let speed = s.cautery.speed_m_per_s;
    let _ = write!(
        out,
        "[safety]\nwatchdog_ms = {t}\nstate_timeout_ms = {t}\nmax_joint_speed_rad_per_s = 0.6\n\
         max_tool_speed_m_per_s = 0.3\n# The cut speed plus 5 % for timing jitter.\n\
         max_cut_speed_m_per_s = {:?}\nworkspace_min_m = [-1.5, -1.5, -0.05]\n\
         workspace_max_m = [1.5, 1.5, 1.5]\n\n",
        speed * 1.05,
        t = p.timeout_ms
    );
    out += "[cautery]\n";
    out += &toml::to_string(&s.cautery)?;
    let _ = write!(
        out,
        "\n[outputs]\ncautery = {{ kind = \"standard\", index = {} }}\n\n",
        p.cautery_output
    );
    // The twin cannot see a person's hand on a manual gripper: its stage is one an external
    // command moves, here a script that hands the position to the rehearsal and waits until
    // the sim's gripper stands there (or says why not).
    let _ = write!(
        out,
        "[gripper]\nmode = \"command\"\ncommand = {:?}\nmax_retraction_m = {:?}\ntimeout_s = 10.0\n\n",
        gripper_command(p.gripper_request),
        p.gripper_travel_m
    );
    let trigger = vec![
        "sh".to_string(),
        "-c".to_string(),
        format!("touch '{}'", p.trigger_file.display()),
    ];
    let _ = write!(
        out,
        "[camera]\ndir = {:?}\ncommand = {:?}\ntimeout_s = 15.0\nur5_flange_from_camera = {}\n\n",
        p.camera_dir.display().to_string(),
        trigger,
        pose(&c.ur5_flange_from_camera)
    );
    out += "[planner]\n";
    out += &toml::to_string(&s.planner)?;
    let mut supervisor = s.supervisor;
    supervisor.policy = SupervisorPolicy::Interactive;
    out += "\n[supervisor]\n";
    out += &toml::to_string(&supervisor)?;
    let resolve = |f: &Path| {
        let p = s.resolve(f);
        std::fs::canonicalize(&p).unwrap_or(p).display().to_string()
    };
    let _ = write!(
        out,
        "\n[procedure]\ntissue_pose = {}\nur10e_urdf = {:?}\ntool_urdf = {:?}\nur5_urdf = {:?}\n\
         grip_x_m = {:?}\ngripper_urdf = {:?}\ngripper_pose = {}\n",
        pose(&s.tissue.pose.to_pose()),
        resolve(&s.robots.ur10e.urdf),
        resolve(Path::new(carina_sim::cell::CAUTERY_URDF)),
        resolve(&s.robots.ur5.urdf),
        p.grip_x_m,
        resolve(Path::new(carina_sim::cell::GRIPPER_URDF)),
        pose(&p.world_from_gripper_base),
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use carina_ur::command::{CommandFailure, run};
    use std::time::Duration;

    /// Runs the served gripper command for `to_m` while this thread plays the rehearsal's
    /// side: waits for the request, checks it, answers with `refusal` (or success).
    fn exchange(to_m: f64, refusal: Option<&str>) -> Result<(), CommandFailure> {
        let d = tempfile::tempdir().unwrap();
        let request = d.path().join(".rehearse-gripper");
        let argv = gripper_command(&request);
        let value = format!("{to_m:?}");
        let cmd = std::thread::spawn(move || {
            run(&argv, &[("retraction_m", &value)], Duration::from_secs(10))
        });
        let mut waited = 0;
        while !request.exists() {
            std::thread::sleep(Duration::from_millis(5));
            waited += 1;
            assert!(waited < 1000, "no request written");
        }
        let asked: f64 = std::fs::read_to_string(&request).unwrap().parse().unwrap();
        assert_eq!(asked, to_m);
        // The command waits for the rehearsal.
        std::thread::sleep(Duration::from_millis(50));
        assert!(!cmd.is_finished());
        if let Some(why) = refusal {
            std::fs::write(gripper_error_file(&request), why).unwrap();
        }
        std::fs::remove_file(&request).unwrap();
        let r = cmd.join().unwrap();
        assert!(!gripper_error_file(&request).exists());
        r
    }

    #[test]
    fn the_gripper_command_hands_the_position_over_and_reports_a_refusal() {
        assert_eq!(exchange(0.003, None), Ok(()));
        match exchange(0.021, Some("retraction past the 20 mm travel")) {
            Err(CommandFailure::Failed(m)) => assert!(m.contains("past the 20 mm travel"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}
