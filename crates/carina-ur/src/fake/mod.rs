//! A fake UR controller for tests and examples (feature `fake`), on loopback only: RTDE
//! (30004), the dashboard (29999), the script port (30002) and the primary interface (30001,
//! its kinematics calibration), backed by a kinematic model of the controller
//! ([`model::ControllerModel`]) that runs Carina's control-program protocol. Programs that do
//! not carry Carina's header are refused. [`FakeConfig::for_arm`] gives it a calibration of
//! its own ([`FAKE_CALIBRATION_DELTAS`]).
//!
//! Bind to `127.0.0.1` with port 0 for parallel tests; bind to another `127.0.0.x` with the
//! standard ports for clients whose ports are fixed (`ur_rtde`). Every thread ends when the
//! [`FakeController`] is dropped. Fault injection: [`FakeController::safety_stop`],
//! [`FakeController::drop_connections`], [`FakeController::stall_outputs`],
//! [`FakeController::inject_rtde_bytes`], [`FakeConfig::missing_fields`].

pub mod model;
mod sessions;

use crate::primary::KinematicsInfo;
use crate::rtde::client::ControllerVersion;
use crate::{Result, UrError};
use carina_core::{ForwardKinematics, UrPose};
use carina_kinematics::DhTable;
use model::ControllerModel;
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How to start a fake controller.
#[derive(Clone)]
pub struct FakeConfig {
    /// Loopback address to bind (anything else is refused).
    pub ip: IpAddr,
    /// RTDE port (0 = ephemeral).
    pub rtde_port: u16,
    /// Dashboard port (0 = ephemeral).
    pub dashboard_port: u16,
    /// Script port (0 = ephemeral).
    pub script_port: u16,
    /// Primary-interface port (0 = ephemeral).
    pub primary_port: u16,
    /// Initial joints (rad).
    pub initial_q: [f64; 6],
    /// Joint speed limits (rad/s): the controller's side of the limits. [`FakeConfig::for_arm`]
    /// takes them from the arm's URDF, as the host's guards do; the default is the UR10e's.
    pub max_qd: [f64; 6],
    /// Forward kinematics for `actual_TCP_pose` (the controller's own: calibrated).
    pub kinematics: Option<Arc<dyn ForwardKinematics>>,
    /// The tool offset the controller reports (`tcp_offset`): `flange_from_tcp` of
    /// `kinematics`.
    pub tcp_offset: UrPose,
    /// The calibration the primary interface sends (none: it sends no kinematics info).
    pub kinematics_info: Option<KinematicsInfo>,
    /// Controller version reported over RTDE.
    pub version: ControllerVersion,
    /// Field names this controller answers `NOT_FOUND` for (fault injection).
    pub missing_fields: Vec<String>,
    /// Simulation step (s); the controller's 500 Hz.
    pub step_s: f64,
    /// The controller's clock is kept by its owner, who calls [`FakeController::step`]
    /// (a simulated cell whose physics steps are the controller's cycles); `false`: a
    /// thread steps it every `step_s` of wall time.
    pub external_clock: bool,
}

impl Default for FakeConfig {
    fn default() -> Self {
        Self {
            ip: IpAddr::V4(Ipv4Addr::LOCALHOST),
            rtde_port: 0,
            dashboard_port: 0,
            script_port: 0,
            primary_port: 0,
            initial_q: [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0],
            max_qd: [2.0 * PI / 3.0, 2.0 * PI / 3.0, PI, PI, PI, PI],
            kinematics: None,
            tcp_offset: UrPose([0.0; 6]),
            kinematics_info: None,
            version: ControllerVersion {
                major: 5,
                minor: 11,
                bugfix: 1,
                build: 108318,
            },
            missing_fields: Vec::new(),
            step_s: 0.002,
            external_clock: false,
        }
    }
}

/// The fake controllers' own calibration: corrections of the size a factory calibration has
/// (tenths of a millimetre and of a milliradian, and the large cancelling `d` offsets of the
/// three parallel axes UR's calibrations are known for). Host FK on the nominal table misses
/// its `actual_TCP_pose` by 0.28 mm at the tests' home (the UR10e with the cautery tool), so
/// every test against a fake exercises the calibration check.
pub const FAKE_CALIBRATION_DELTAS: DhTable = DhTable {
    theta_rad: [1.1e-4, -1.8e-4, 2.6e-4, -1.5e-4, 2.0e-4, -0.8e-4],
    a_m: [1.5e-5, 2.9e-4, -2.4e-4, 1.2e-5, -1.8e-5, 0.0],
    d_m: [3.5e-5, 0.1093, -0.2277, 0.1185, 9.0e-5, -6.0e-5],
    alpha_rad: [-1.2e-4, 2.8e-4, -2.3e-4, 1.6e-4, -0.9e-4, 0.0],
};

impl FakeConfig {
    /// A controller for the arm `model` (loaded from its URDF, nominal) at rest at
    /// `initial_q`, with a calibration of its own ([`FAKE_CALIBRATION_DELTAS`] on the
    /// model's DH table): its `actual_TCP_pose` is the calibrated FK with `model`'s tool
    /// (reported as `tcp_offset`), its primary interface sends the calibrated table, and its
    /// joint speed limits are the URDF's, as the host's guards take them. Ports are ephemeral
    /// on 127.0.0.1.
    pub fn for_arm(model: Arc<carina_kinematics::ArmModel>, initial_q: [f64; 6]) -> Result<Self> {
        Self::for_arm_with_deltas(model, initial_q, &FAKE_CALIBRATION_DELTAS)
    }

    /// [`FakeConfig::for_arm`] with the calibration corrections `deltas` (all zero: a
    /// controller that computes with the nominal table, as the rehearsal's simulated arms
    /// move).
    pub fn for_arm_with_deltas(
        model: Arc<carina_kinematics::ArmModel>,
        initial_q: [f64; 6],
        deltas: &DhTable,
    ) -> Result<Self> {
        let v = &model.limits().max_velocity_rad_per_s;
        let max_qd = std::array::from_fn(|i| v.get(i).copied().unwrap_or(f64::INFINITY));
        let info = KinematicsInfo {
            checksum: [
                0x5eed_0001,
                0x5eed_0002,
                0x5eed_0003,
                0x5eed_0004,
                0x5eed_0005,
                0x5eed_0006,
            ],
            dh: DhTable::nominal(&model.dh()).plus(deltas),
            calibration_status: 2,
        };
        let calibrated = model
            .nominal()
            .with_dh_calibration(&info.dh, info.checksum)
            .map_err(|e| UrError::Refused(format!("fake controller calibration: {e}")))?;
        Ok(Self {
            initial_q,
            max_qd,
            tcp_offset: UrPose::from_isometry(&model.flange_from_tcp()),
            kinematics: Some(Arc::new(calibrated)),
            kinematics_info: Some(info),
            ..Self::default()
        })
    }
}

pub(crate) struct Ctl {
    pub(crate) model: Mutex<ControllerModel>,
    pub(crate) cfg: FakeConfig,
    pub(crate) stop: AtomicBool,
    /// Sessions compare against this to learn they must drop.
    pub(crate) epoch: AtomicU64,
    pub(crate) stall_until: Mutex<Option<Instant>>,
    pub(crate) inject: Mutex<Vec<Vec<u8>>>,
    /// Input fields claimed by an RTDE session (`IN_USE` for others).
    pub(crate) claimed: Mutex<BTreeMap<String, u64>>,
    pub(crate) next_session: AtomicU64,
}

impl Ctl {
    pub(crate) fn model(&self) -> MutexGuard<'_, ControllerModel> {
        self.model.lock().unwrap_or_else(|e| e.into_inner())
    }
    pub(crate) fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// A running fake controller.
pub struct FakeController {
    ctl: Arc<Ctl>,
    rtde: SocketAddr,
    dashboard: SocketAddr,
    script: SocketAddr,
    primary: SocketAddr,
    threads: Vec<JoinHandle<()>>,
}

fn bind(ip: IpAddr, port: u16, what: &str) -> Result<TcpListener> {
    let l = TcpListener::bind(SocketAddr::new(ip, port))
        .map_err(|e| UrError::io(format!("fake {what}: bind {ip}:{port}"), e))?;
    l.set_nonblocking(true)
        .map_err(|e| UrError::io(format!("fake {what}: nonblocking"), e))?;
    Ok(l)
}

impl FakeController {
    /// Binds the three ports and starts the controller.
    pub fn start(cfg: FakeConfig) -> Result<Self> {
        if !cfg.ip.is_loopback() {
            return Err(UrError::Refused(format!(
                "the fake controller binds loopback addresses only, not {}",
                cfg.ip
            )));
        }
        let lr = bind(cfg.ip, cfg.rtde_port, "rtde")?;
        let ld = bind(cfg.ip, cfg.dashboard_port, "dashboard")?;
        let ls = bind(cfg.ip, cfg.script_port, "script")?;
        let lp = bind(cfg.ip, cfg.primary_port, "primary")?;
        let addr = |l: &TcpListener| {
            l.local_addr()
                .map_err(|e| UrError::io("fake: local address", e))
        };
        let (rtde, dashboard, script, primary) = (addr(&lr)?, addr(&ld)?, addr(&ls)?, addr(&lp)?);
        let mut model = ControllerModel::new(cfg.initial_q, cfg.max_qd, cfg.kinematics.clone());
        model.tcp_offset = cfg.tcp_offset;
        let ctl = Arc::new(Ctl {
            model: Mutex::new(model),
            cfg,
            stop: AtomicBool::new(false),
            epoch: AtomicU64::new(0),
            stall_until: Mutex::new(None),
            inject: Mutex::new(Vec::new()),
            claimed: Mutex::new(BTreeMap::new()),
            next_session: AtomicU64::new(1),
        });
        let mut threads = Vec::new();
        if !ctl.cfg.external_clock {
            let c = Arc::clone(&ctl);
            threads.push(std::thread::spawn(move || sessions::step_loop(c)));
        }
        for (l, kind) in [
            (lr, sessions::Kind::Rtde),
            (ld, sessions::Kind::Dashboard),
            (ls, sessions::Kind::Script),
            (lp, sessions::Kind::Primary),
        ] {
            let c = Arc::clone(&ctl);
            threads.push(std::thread::spawn(move || {
                sessions::accept_loop(c, l, kind)
            }));
        }
        Ok(Self {
            ctl,
            rtde,
            dashboard,
            script,
            primary,
            threads,
        })
    }

    /// RTDE endpoint.
    pub fn rtde_addr(&self) -> SocketAddr {
        self.rtde
    }
    /// Dashboard endpoint.
    pub fn dashboard_addr(&self) -> SocketAddr {
        self.dashboard
    }
    /// Primary-interface endpoint.
    pub fn primary_addr(&self) -> SocketAddr {
        self.primary
    }

    /// Script endpoint.
    pub fn script_addr(&self) -> SocketAddr {
        self.script
    }

    /// Advances the controller by `dt_s`: its program (watchdog included), servo and clock
    /// (`timestamp`). For a controller started with [`FakeConfig::external_clock`]; one
    /// with its own stepping thread would run twice as fast.
    pub fn step(&self, dt_s: f64) {
        self.ctl.model().step(dt_s);
    }

    /// Runs `f` on the controller's model (read its state, or change it).
    pub fn with_model<T>(&self, f: impl FnOnce(&mut ControllerModel) -> T) -> T {
        f(&mut self.ctl.model())
    }

    /// Joint positions now.
    pub fn q(&self) -> [f64; 6] {
        self.ctl.model().q
    }

    /// Digital output bits now (standard 0–7, configurable 8–15).
    pub fn digital_outputs(&self) -> u16 {
        self.ctl.model().digital_out
    }

    /// Raises a protective stop (`model::SAFETY_PROTECTIVE_STOP`) or safeguard stop.
    pub fn safety_stop(&self, mode: i32) {
        self.ctl.model().safety_stop(mode);
    }

    /// Closes every open connection (new ones are accepted).
    pub fn drop_connections(&self) {
        self.ctl.epoch.fetch_add(1, Ordering::SeqCst);
    }

    /// Stops sending RTDE data packages for `d` (connections stay open).
    pub fn stall_outputs(&self, d: Duration) {
        *self
            .ctl
            .stall_until
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = Some(Instant::now() + d);
    }

    /// Writes raw bytes into every RTDE session's output stream (malformed packets).
    pub fn inject_rtde_bytes(&self, bytes: Vec<u8>) {
        self.ctl
            .inject
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(bytes);
    }
}

impl Drop for FakeController {
    fn drop(&mut self) {
        self.ctl.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
