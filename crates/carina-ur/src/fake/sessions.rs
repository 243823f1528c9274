//! The fake controller's threads: the 500 Hz step loop, acceptors and one thread per session.

use super::Ctl;
use super::model::{ControllerModel, SAFETY_NORMAL, SAFETY_PROTECTIVE_STOP};
use crate::digital_out::OutputKind;
use crate::rtde::fields::{Direction, lookup};
use crate::rtde::{
    CONTROL_PACKAGE_PAUSE, CONTROL_PACKAGE_SETUP_INPUTS, CONTROL_PACKAGE_SETUP_OUTPUTS,
    CONTROL_PACKAGE_START, DATA_PACKAGE, FieldType, GET_URCONTROL_VERSION, Packet, PacketReader,
    REQUEST_PROTOCOL_VERSION, Recipe, TEXT_MESSAGE, Value,
};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

#[derive(Clone, Copy)]
pub(crate) enum Kind {
    Rtde,
    Dashboard,
    Script,
    Primary,
}

pub(crate) fn step_loop(ctl: Arc<Ctl>) {
    let dt = ctl.cfg.step_s;
    let period = Duration::from_secs_f64(dt);
    let mut next = Instant::now();
    while !ctl.stopped() {
        ctl.model().step(dt);
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else if now - next > Duration::from_millis(50) {
            next = now;
        }
    }
}

pub(crate) fn accept_loop(ctl: Arc<Ctl>, listener: TcpListener, kind: Kind) {
    let mut sessions: Vec<JoinHandle<()>> = Vec::new();
    while !ctl.stopped() {
        match listener.accept() {
            Ok((s, _)) => {
                let c = Arc::clone(&ctl);
                let epoch = ctl.epoch.load(Ordering::SeqCst);
                let _ = s.set_nonblocking(false);
                let _ = s.set_nodelay(true);
                sessions.push(std::thread::spawn(move || match kind {
                    Kind::Rtde => rtde_session(c, s, epoch),
                    Kind::Dashboard => dashboard_session(c, s, epoch),
                    Kind::Script => script_session(c, s, epoch),
                    Kind::Primary => primary_session(c, s, epoch),
                }));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
        sessions.retain(|h| !h.is_finished());
    }
    for h in sessions {
        let _ = h.join();
    }
}

fn alive(ctl: &Ctl, epoch: u64) -> bool {
    !ctl.stopped() && ctl.epoch.load(Ordering::SeqCst) == epoch
}

fn text_message(msg: &str) -> Packet {
    let m = &msg.as_bytes()[..msg.len().min(255)];
    let src = b"carina-fake";
    let mut p = vec![m.len() as u8];
    p.extend_from_slice(m);
    p.push(src.len() as u8);
    p.extend_from_slice(src);
    p.push(1); // warning level: info
    Packet::new(TEXT_MESSAGE, p)
}

fn reg(name: &str, prefix: &str) -> Option<usize> {
    name.strip_prefix(prefix)?
        .parse::<usize>()
        .ok()
        .filter(|i| *i < 48)
}

/// The value of an output field, from the simulated robot.
fn output_value(sim: &ControllerModel, name: &str, t: FieldType) -> Value {
    let pose = || Value::Vector6d(sim.tcp_pose().0);
    let playing = sim.runtime_state == 2;
    match name {
        "timestamp" => Value::Double(sim.t_s),
        "actual_q" => Value::Vector6d(sim.actual_q()),
        "actual_qd" => Value::Vector6d(sim.actual_qd()),
        "target_q" => Value::Vector6d(sim.q),
        "target_qd" => Value::Vector6d(sim.qd),
        "actual_TCP_pose" | "target_TCP_pose" => pose(),
        "tcp_offset" => Value::Vector6d(sim.tcp_offset.0),
        "runtime_state" => Value::Uint32(sim.runtime_state),
        "robot_mode" => Value::Int32(sim.robot_mode),
        "safety_mode" | "safety_status" => Value::Int32(sim.safety_mode),
        "actual_digital_output_bits" => Value::Uint64(u64::from(sim.digital_out)),
        "speed_scaling" | "target_speed_fraction" => Value::Double(1.0),
        "joint_mode" => Value::Vector6Int32([253; 6]),
        "joint_temperatures" => Value::Vector6d([30.0; 6]),
        "actual_main_voltage" | "actual_robot_voltage" => Value::Double(48.0),
        "actual_joint_voltage" => Value::Vector6d([48.0; 6]),
        "robot_status_bits" => Value::Uint32(1 | (u32::from(playing) << 1)),
        "safety_status_bits" => Value::Uint32(match sim.safety_mode {
            SAFETY_NORMAL => 1,
            SAFETY_PROTECTIVE_STOP => 1 << 2,
            _ => 1 << 6,
        }),
        _ => {
            if let Some(i) = reg(name, "output_int_register_") {
                Value::Int32(sim.out_int[i])
            } else if let Some(i) = reg(name, "output_double_register_") {
                Value::Double(sim.out_double[i])
            } else if let Some(i) = reg(name, "input_int_register_") {
                Value::Int32(sim.in_int[i])
            } else if let Some(i) = reg(name, "input_double_register_") {
                Value::Double(sim.in_double[i])
            } else {
                t.zero()
            }
        }
    }
}

fn apply_inputs(sim: &mut ControllerModel, recipe: &Recipe, values: &[Value]) {
    let mut masks = [None::<u8>, None];
    let mut vals = [None::<u8>, None];
    for (name, v) in recipe.names.iter().zip(values) {
        match (name.as_str(), *v) {
            ("standard_digital_output_mask", Value::Uint8(m)) => masks[0] = Some(m),
            ("standard_digital_output", Value::Uint8(x)) => vals[0] = Some(x),
            ("configurable_digital_output_mask", Value::Uint8(m)) => masks[1] = Some(m),
            ("configurable_digital_output", Value::Uint8(x)) => vals[1] = Some(x),
            (n, Value::Int32(x)) => {
                if let Some(i) = reg(n, "input_int_register_") {
                    sim.in_int[i] = x;
                }
            }
            (n, Value::Double(x)) => {
                if let Some(i) = reg(n, "input_double_register_") {
                    sim.in_double[i] = x;
                }
            }
            _ => {}
        }
    }
    for (b, kind) in [OutputKind::Standard, OutputKind::Configurable]
        .into_iter()
        .enumerate()
    {
        if let (Some(m), Some(x)) = (masks[b], vals[b]) {
            sim.write_outputs(kind, m, x);
        }
    }
}

struct RtdeSession {
    id: u64,
    outputs: Vec<(Recipe, Duration, Instant)>,
    inputs: Vec<Recipe>,
    next_recipe_id: u8,
    started: bool,
}

fn parse_names(bytes: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(bytes)
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

impl RtdeSession {
    fn handle(&mut self, ctl: &Ctl, p: Packet) -> Option<Packet> {
        match p.kind {
            REQUEST_PROTOCOL_VERSION => {
                let v = (p.payload.len() == 2)
                    .then(|| u16::from_be_bytes([p.payload[0], p.payload[1]]));
                Some(Packet::new(
                    p.kind,
                    vec![u8::from(matches!(v, Some(1 | 2)))],
                ))
            }
            GET_URCONTROL_VERSION => {
                let v = ctl.cfg.version;
                let mut b = Vec::new();
                for x in [v.major, v.minor, v.bugfix, v.build] {
                    b.extend_from_slice(&x.to_be_bytes());
                }
                Some(Packet::new(p.kind, b))
            }
            CONTROL_PACKAGE_SETUP_OUTPUTS => {
                if p.payload.len() < 8 {
                    return Some(Packet::new(p.kind, vec![0]));
                }
                let mut f = [0u8; 8];
                f.copy_from_slice(&p.payload[..8]);
                let freq = f64::from_be_bytes(f);
                let names = parse_names(&p.payload[8..]);
                let types: Vec<Option<FieldType>> = names
                    .iter()
                    .map(|n| {
                        if ctl.cfg.missing_fields.contains(n) {
                            None
                        } else {
                            lookup(n).map(|(t, _)| t)
                        }
                    })
                    .collect();
                Some(self.setup_reply(p.kind, names, types, Some(freq), ctl))
            }
            CONTROL_PACKAGE_SETUP_INPUTS => {
                let names = parse_names(&p.payload);
                let claimed = ctl.claimed.lock().unwrap_or_else(|e| e.into_inner());
                let mut in_use = false;
                let types: Vec<Option<FieldType>> = names
                    .iter()
                    .map(|n| {
                        if claimed.get(n).is_some_and(|s| *s != self.id) {
                            in_use = true;
                            return None;
                        }
                        match lookup(n) {
                            Some((t, Direction::Input)) if !ctl.cfg.missing_fields.contains(n) => {
                                Some(t)
                            }
                            _ => None,
                        }
                    })
                    .collect();
                drop(claimed);
                if in_use {
                    let text: Vec<String> = names
                        .iter()
                        .zip(&types)
                        .map(|(_, t)| t.map_or("IN_USE".to_string(), |t| t.name().to_string()))
                        .collect();
                    let mut b = vec![0];
                    b.extend_from_slice(text.join(",").as_bytes());
                    return Some(Packet::new(p.kind, b));
                }
                Some(self.setup_reply(p.kind, names, types, None, ctl))
            }
            CONTROL_PACKAGE_START => {
                self.started = !self.outputs.is_empty();
                let now = Instant::now();
                for o in &mut self.outputs {
                    o.2 = now;
                }
                Some(Packet::new(p.kind, vec![u8::from(self.started)]))
            }
            CONTROL_PACKAGE_PAUSE => {
                self.started = false;
                Some(Packet::new(p.kind, vec![1]))
            }
            DATA_PACKAGE => {
                let id = p.payload.first().copied().unwrap_or(0);
                let Some(r) = self.inputs.iter().find(|r| r.id == id) else {
                    return Some(text_message(&format!(
                        "data package for unknown input recipe {id}"
                    )));
                };
                match r.decode_data(&p.payload) {
                    Ok(v) => {
                        apply_inputs(&mut ctl.model(), r, &v);
                        None
                    }
                    Err(e) => Some(text_message(&format!("rejected input: {e}"))),
                }
            }
            other => Some(text_message(&format!("unknown packet type {other}"))),
        }
    }

    fn setup_reply(
        &mut self,
        kind: u8,
        names: Vec<String>,
        types: Vec<Option<FieldType>>,
        freq: Option<f64>,
        ctl: &Ctl,
    ) -> Packet {
        let text: Vec<&str> = types
            .iter()
            .map(|t| t.map_or("NOT_FOUND", |t| t.name()))
            .collect();
        let ok =
            !names.is_empty() && types.iter().all(Option::is_some) && self.next_recipe_id < 255;
        let freq_ok = freq.is_none_or(|f| f.is_finite() && f > 0.0 && f <= 500.0);
        let id = if ok && freq_ok {
            let id = self.next_recipe_id;
            self.next_recipe_id += 1;
            let recipe = Recipe {
                id,
                names: names.clone(),
                types: types.iter().flatten().copied().collect(),
            };
            match freq {
                Some(f) => {
                    self.outputs
                        .push((recipe, Duration::from_secs_f64(1.0 / f), Instant::now()))
                }
                None => {
                    let mut claimed = ctl.claimed.lock().unwrap_or_else(|e| e.into_inner());
                    for n in &names {
                        claimed.insert(n.clone(), self.id);
                    }
                    self.inputs.push(recipe);
                }
            }
            id
        } else {
            0
        };
        let mut b = vec![id];
        b.extend_from_slice(text.join(",").as_bytes());
        Packet::new(kind, b)
    }
}

fn rtde_session(ctl: Arc<Ctl>, mut s: TcpStream, epoch: u64) {
    let _ = s.set_read_timeout(Some(Duration::from_millis(1)));
    let _ = s.set_write_timeout(Some(Duration::from_secs(1)));
    let mut sess = RtdeSession {
        id: ctl.next_session.fetch_add(1, Ordering::SeqCst),
        outputs: Vec::new(),
        inputs: Vec::new(),
        next_recipe_id: 1,
        started: false,
    };
    let mut reader = PacketReader::new();
    'session: while alive(&ctl, epoch) {
        if reader.fill(&mut s, "fake rtde").is_err() {
            break;
        }
        loop {
            match reader.next_packet() {
                Ok(Some(p)) => {
                    if let Some(reply) = sess.handle(&ctl, p)
                        && reply.write_to(&mut s, "fake rtde").is_err()
                    {
                        break 'session;
                    }
                }
                Ok(None) => break,
                // A corrupt header: the real controller drops such a client.
                Err(_) => break 'session,
            }
        }
        let injected: Vec<Vec<u8>> =
            std::mem::take(&mut *ctl.inject.lock().unwrap_or_else(|e| e.into_inner()));
        for b in injected {
            if s.write_all(&b).is_err() {
                break 'session;
            }
        }
        let stalled = ctl
            .stall_until
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some_and(|t| Instant::now() < t);
        if sess.started && !stalled {
            let now = Instant::now();
            for (recipe, period, due) in &mut sess.outputs {
                if now < *due {
                    continue;
                }
                *due += *period;
                if now > *due + *period * 4 {
                    *due = now + *period;
                }
                let values: Vec<Value> = {
                    let sim = ctl.model();
                    recipe
                        .names
                        .iter()
                        .zip(&recipe.types)
                        .map(|(n, t)| output_value(&sim, n, *t))
                        .collect()
                };
                let ok = recipe
                    .encode_data(&values)
                    .and_then(|p| p.write_to(&mut s, "fake rtde"));
                if ok.is_err() {
                    break 'session;
                }
            }
        }
    }
    let _ = s.shutdown(std::net::Shutdown::Both);
    ctl.claimed
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|_, v| *v != sess.id);
}

fn dashboard_reply(sim: &mut ControllerModel, cmd: &str) -> String {
    let safety = match sim.safety_mode {
        1 => "NORMAL",
        3 => "PROTECTIVE_STOP",
        5 => "SAFEGUARD_STOP",
        _ => "FAULT",
    };
    let program = sim
        .loaded
        .as_ref()
        .map_or("<unnamed>", |_| "carina_control");
    match cmd {
        "play" => {
            if sim.play() {
                "Starting program".into()
            } else {
                "Failed to execute: play".into()
            }
        }
        "stop" => {
            if sim.program.is_some() {
                sim.stop_program();
                "Stopped".into()
            } else {
                "Failed to execute: stop".into()
            }
        }
        "pause" => "Failed to execute: pause".into(),
        "robotmode" => format!(
            "Robotmode: {}",
            crate::robot::state::robot_mode_name(sim.robot_mode)
        ),
        "safetystatus" => format!("Safetystatus: {safety}"),
        "safetymode" => format!("Safetymode: {safety}"),
        "unlock protective stop" => {
            if sim.safety_mode == SAFETY_PROTECTIVE_STOP {
                sim.safety_mode = SAFETY_NORMAL;
                "Protective stop releasing".into()
            } else {
                "Cannot unlock protective stop: the robot is not in protective stop".into()
            }
        }
        "running" => format!("Program running: {}", sim.runtime_state == 2),
        "programState" => format!(
            "{} {program}",
            crate::robot::state::runtime_state_name(sim.runtime_state)
        ),
        "PolyscopeVersion" => "URSoftware 5.11.1.108318 (Mar 22 2021)".into(),
        "power on" => "Powering on".into(),
        "brake release" => "Brake releasing".into(),
        "get serial number" => "20205500001".into(),
        "get robot model" => "UR10".into(),
        "is in remote control" => "true".into(),
        "get loaded program" => format!("Loaded program: {program}"),
        "close popup" => "closing popup".into(),
        "close safety popup" => "closing safety popup".into(),
        other => format!("could not understand: '{other}'"),
    }
}

fn dashboard_session(ctl: Arc<Ctl>, s: TcpStream, epoch: u64) {
    let _ = s.set_read_timeout(Some(Duration::from_millis(20)));
    let Ok(mut w) = s.try_clone() else { return };
    if w.write_all(b"Connected: Universal Robots Dashboard Server\n")
        .is_err()
    {
        return;
    }
    let mut r = BufReader::new(s);
    let mut line = String::new();
    while alive(&ctl, epoch) {
        match (&mut r).take(4096).read_line(&mut line) {
            Ok(0) => break,
            Ok(_) if line.ends_with('\n') => {
                let cmd = line.trim().to_string();
                line.clear();
                if cmd == "quit" {
                    let _ = w.write_all(b"Disconnected\n");
                    break;
                }
                let reply = dashboard_reply(&mut ctl.model(), &cmd);
                if w.write_all(format!("{reply}\n").as_bytes()).is_err() {
                    break;
                }
            }
            Ok(_) => {
                if line.len() >= 4096 {
                    break;
                }
            }
            Err(_) => {}
        }
    }
    let _ = w.shutdown(std::net::Shutdown::Both);
}

/// Most bytes accepted for one program.
const MAX_PROGRAM: usize = 1 << 20;

fn script_session(ctl: Arc<Ctl>, mut s: TcpStream, epoch: u64) {
    let _ = s.set_read_timeout(Some(Duration::from_millis(10)));
    let mut buf: Vec<u8> = Vec::new();
    let mut last_data = Instant::now();
    let mut chunk = [0u8; 4096];
    let submit = |buf: &mut Vec<u8>| {
        if !buf.is_empty() {
            let text = String::from_utf8_lossy(buf).into_owned();
            ctl.model().receive_program(&text);
            buf.clear();
        }
    };
    while alive(&ctl, epoch) {
        match s.read(&mut chunk) {
            Ok(0) => {
                submit(&mut buf);
                break;
            }
            Ok(n) => {
                buf.extend_from_slice(&chunk[..n]);
                last_data = Instant::now();
                if buf.len() > MAX_PROGRAM {
                    break;
                }
            }
            Err(_) => {
                // A client that keeps the connection open: a pause ends the program text.
                if last_data.elapsed() > Duration::from_millis(100) {
                    submit(&mut buf);
                }
            }
        }
    }
}

/// The primary interface: a version message on connect, then a robot-state message carrying
/// the kinematics info every 100 ms (the controller's 10 Hz); nothing read.
fn primary_session(ctl: Arc<Ctl>, mut s: TcpStream, epoch: u64) {
    let mut version = vec![0u8; 8 + 2];
    version.push(3); // robot message type: version
    let name = b"URControl";
    version.push(name.len() as u8);
    version.extend_from_slice(name);
    let v = ctl.cfg.version;
    version.extend_from_slice(&[v.major as u8, v.minor as u8]);
    version.extend_from_slice(&(v.bugfix as i32).to_be_bytes());
    version.extend_from_slice(&(v.build as i32).to_be_bytes());
    if s.write_all(&crate::primary::message(
        crate::primary::MESSAGE_VERSION,
        &version,
    ))
    .is_err()
    {
        return;
    }
    while alive(&ctl, epoch) {
        if let Some(info) = &ctl.cfg.kinematics_info
            && s.write_all(&crate::primary::robot_state_message(info))
                .is_err()
        {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}
