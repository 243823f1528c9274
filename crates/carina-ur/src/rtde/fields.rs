//! RTDE field names and their types (the controller's variable table, as in
//! Universal_Robots_Client_Library `src/rtde/data_package.cpp` and the RTDE guide).

use super::FieldType;

/// Whether a field may appear in an output recipe (controller → client), an input recipe
/// (client → controller), or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Readable only.
    Output,
    /// Writable (and readable, as the input registers are).
    Input,
}

const OUTPUTS: &[(&str, FieldType)] = {
    use FieldType::*;
    &[
        ("timestamp", Double),
        ("target_q", Vector6d),
        ("target_qd", Vector6d),
        ("target_qdd", Vector6d),
        ("target_current", Vector6d),
        ("target_moment", Vector6d),
        ("actual_q", Vector6d),
        ("actual_qd", Vector6d),
        ("actual_current", Vector6d),
        ("actual_current_window", Vector6d),
        ("joint_control_output", Vector6d),
        ("actual_TCP_pose", Vector6d),
        ("actual_TCP_speed", Vector6d),
        ("actual_TCP_force", Vector6d),
        ("target_TCP_pose", Vector6d),
        ("target_TCP_speed", Vector6d),
        ("actual_digital_input_bits", Uint64),
        ("joint_temperatures", Vector6d),
        ("actual_execution_time", Double),
        ("robot_mode", Int32),
        ("joint_mode", Vector6Int32),
        ("safety_mode", Int32),
        ("safety_status", Int32),
        ("actual_tool_accelerometer", Vector3d),
        ("speed_scaling", Double),
        ("target_speed_fraction", Double),
        ("actual_momentum", Double),
        ("actual_main_voltage", Double),
        ("actual_robot_voltage", Double),
        ("actual_robot_current", Double),
        ("actual_joint_voltage", Vector6d),
        ("actual_digital_output_bits", Uint64),
        ("runtime_state", Uint32),
        ("elbow_position", Vector3d),
        ("elbow_velocity", Vector3d),
        ("robot_status_bits", Uint32),
        ("safety_status_bits", Uint32),
        ("analog_io_types", Uint32),
        ("standard_analog_input0", Double),
        ("standard_analog_input1", Double),
        ("standard_analog_output0", Double),
        ("standard_analog_output1", Double),
        ("io_current", Double),
        ("euromap67_input_bits", Uint32),
        ("euromap67_output_bits", Uint32),
        ("euromap67_24V_voltage", Double),
        ("euromap67_24V_current", Double),
        ("tool_mode", Uint32),
        ("tool_analog_input_types", Uint32),
        ("tool_analog_input0", Double),
        ("tool_analog_input1", Double),
        ("tool_output_voltage", Int32),
        ("tool_output_current", Double),
        ("tool_temperature", Double),
        ("tcp_force_scalar", Double),
        ("output_bit_registers0_to_31", Uint32),
        ("output_bit_registers32_to_63", Uint32),
        ("payload", Double),
        ("payload_cog", Vector3d),
        ("payload_inertia", Vector6d),
        ("script_control_line", Uint32),
        ("ft_raw_wrench", Vector6d),
        ("joint_position_deviation_ratio", Double),
        ("collision_detection_ratio", Double),
        ("time_scale_source", Int32),
        ("tcp_offset", Vector6d),
    ]
};

const INPUTS: &[(&str, FieldType)] = {
    use FieldType::*;
    &[
        ("speed_slider_mask", Uint32),
        ("speed_slider_fraction", Double),
        ("standard_digital_output_mask", Uint8),
        ("standard_digital_output", Uint8),
        ("configurable_digital_output_mask", Uint8),
        ("configurable_digital_output", Uint8),
        ("tool_digital_output_mask", Uint8),
        ("tool_digital_output", Uint8),
        ("tool_output_mode", Uint8),
        ("tool_digital_output0_mode", Uint8),
        ("tool_digital_output1_mode", Uint8),
        ("standard_analog_output_mask", Uint8),
        ("standard_analog_output_type", Uint8),
        ("standard_analog_output_0", Double),
        ("standard_analog_output_1", Double),
        ("input_bit_registers0_to_31", Uint32),
        ("input_bit_registers32_to_63", Uint32),
        ("external_force_torque", Vector6d),
    ]
};

/// Parses `prefix<N>` with `N` in `0..=max`.
fn register_index(name: &str, prefix: &str, max: u32) -> Option<u32> {
    let rest = name.strip_prefix(prefix)?;
    if rest.is_empty() || (rest.len() > 1 && rest.starts_with('0')) {
        return None;
    }
    rest.parse::<u32>().ok().filter(|&i| i <= max)
}

/// The type and direction of a field name, `None` for a name the controller does not know
/// (it answers `NOT_FOUND`).
pub fn lookup(name: &str) -> Option<(FieldType, Direction)> {
    if let Some((_, t)) = OUTPUTS.iter().find(|(n, _)| *n == name) {
        return Some((*t, Direction::Output));
    }
    if let Some((_, t)) = INPUTS.iter().find(|(n, _)| *n == name) {
        return Some((*t, Direction::Input));
    }
    let registers = [
        (
            "output_int_register_",
            47,
            FieldType::Int32,
            Direction::Output,
        ),
        (
            "output_double_register_",
            47,
            FieldType::Double,
            Direction::Output,
        ),
        (
            "output_bit_register_",
            127,
            FieldType::Bool,
            Direction::Output,
        ),
        (
            "input_int_register_",
            47,
            FieldType::Int32,
            Direction::Input,
        ),
        (
            "input_double_register_",
            47,
            FieldType::Double,
            Direction::Input,
        ),
        (
            "input_bit_register_",
            127,
            FieldType::Bool,
            Direction::Input,
        ),
    ];
    registers
        .iter()
        .find(|(p, max, _, _)| register_index(name, p, *max).is_some())
        .map(|(_, _, t, d)| (*t, *d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_fields_have_their_types() {
        assert_eq!(
            lookup("actual_q"),
            Some((FieldType::Vector6d, Direction::Output))
        );
        assert_eq!(
            lookup("runtime_state"),
            Some((FieldType::Uint32, Direction::Output))
        );
        assert_eq!(
            lookup("input_int_register_47"),
            Some((FieldType::Int32, Direction::Input))
        );
        assert_eq!(
            lookup("standard_digital_output"),
            Some((FieldType::Uint8, Direction::Input))
        );
    }

    #[test]
    fn unknown_and_out_of_range_names_are_not_found() {
        for bad in [
            "actual_qq",
            "input_int_register_48",
            "input_int_register_",
            "input_int_register_07",
            "output_double_register_-1",
            "",
        ] {
            assert_eq!(lookup(bad), None, "{bad}");
        }
    }
}
