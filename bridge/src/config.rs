//! The bridge's configuration: TOML, every key documented in [`DOCUMENTED`] (which
//! `inhand-bridge --help-config` prints and a test parses back to the defaults).

use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The documented configuration with its defaults.
pub const DOCUMENTED: &str = r#"# inhand-bridge configuration (TOML). Every key is optional; these are the defaults.

service_prefix = "inhand"     # the daemon's iceoryx2 service prefix (the bridge serves P/fleet beside it)
robot = ""                    # this robot's name in the fleet: letters, digits, '-', '_', '.', at most 32
                              # bytes; "" takes the host name

[zenoh]
mode = "peer"                 # "peer" (talk to other peers directly) or "client" (through a router)
connect = []                  # endpoints to connect to, e.g. ["tcp/10.0.0.2:7447"]
listen = []                   # endpoints to listen on, e.g. ["tcp/0.0.0.0:7447"]; [] keeps Zenoh's default
multicast_scouting = true     # find peers on the local network by UDP multicast (224.0.0.224:7446);
                              # false sends nothing to any address but the endpoints above
config_file = ""              # a Zenoh JSON5 configuration for everything else (TLS, access control,
                              # routers); the keys above override its mode, endpoints and scouting

[fleet]
enabled = true                # share this robot's learned counts and import the others'
key = "inhand/fleet"          # the key expression prefix the fleet shares: counts go under KEY/<origin>
publish_interval_s = 1.0      # at most one publish of this robot's counts per interval, and only when
                              # they changed, 0.05-3600
resync_interval_s = 30.0      # ask every peer for its latest counts this often (a peer that missed a
                              # publish catches up), 1-86400

[ros]
enabled = true                # serve the ROS 2 services and topics of ros/inhand_msgs, as rmw_zenoh maps
                              # them (so ROS 2 nodes with RMW_IMPLEMENTATION=rmw_zenoh_cpp reach them)
domain_id = 0                 # ROS_DOMAIN_ID, 0-232
namespace = "/inhand"         # the node's namespace: services are /inhand/plan_grasp_sequence, ...
node_name = "inhand_bridge"   # the node's name: letters, digits and '_'
"#;

/// Why a configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML of this shape.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What toml said (line, column, key).
        message: String,
    },
    /// A value out of range.
    #[error("{key} = {value}: {why}")]
    Value {
        /// The key.
        key: &'static str,
        /// The value given.
        value: String,
        /// What is expected.
        why: &'static str,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct File {
    service_prefix: String,
    robot: String,
    zenoh: ZenohFile,
    fleet: FleetFile,
    ros: RosFile,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RosFile {
    enabled: bool,
    domain_id: i64,
    namespace: String,
    node_name: String,
}

impl Default for RosFile {
    fn default() -> RosFile {
        RosFile {
            enabled: true,
            domain_id: 0,
            namespace: "/inhand".into(),
            node_name: "inhand_bridge".into(),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ZenohFile {
    mode: String,
    connect: Vec<String>,
    listen: Vec<String>,
    multicast_scouting: bool,
    config_file: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct FleetFile {
    enabled: bool,
    key: String,
    publish_interval_s: f64,
    resync_interval_s: f64,
}

impl Default for File {
    fn default() -> File {
        File {
            service_prefix: "inhand".into(),
            robot: String::new(),
            zenoh: ZenohFile::default(),
            fleet: FleetFile::default(),
            ros: RosFile::default(),
        }
    }
}

impl Default for ZenohFile {
    fn default() -> ZenohFile {
        ZenohFile {
            mode: "peer".into(),
            connect: Vec::new(),
            listen: Vec::new(),
            multicast_scouting: true,
            config_file: String::new(),
        }
    }
}

impl Default for FleetFile {
    fn default() -> FleetFile {
        FleetFile {
            enabled: true,
            key: "inhand/fleet".into(),
            publish_interval_s: 1.0,
            resync_interval_s: 30.0,
        }
    }
}

/// Zenoh's session settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ZenohConfig {
    /// "peer" or "client".
    pub mode: String,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Multicast scouting on.
    pub multicast_scouting: bool,
    /// A Zenoh JSON5 file for the rest.
    pub config_file: Option<PathBuf>,
}

/// The fleet's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetConfig {
    /// Share and import counts.
    pub enabled: bool,
    /// The key expression prefix.
    pub key: String,
    /// Most one publish per this.
    pub publish_interval: Duration,
    /// Ask every peer this often.
    pub resync_interval: Duration,
}

/// The bridge's validated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// The daemon's prefix.
    pub service_prefix: String,
    /// This robot's name.
    pub robot: String,
    /// Zenoh.
    pub zenoh: ZenohConfig,
    /// The fleet.
    pub fleet: FleetConfig,
    /// The ROS 2 node.
    pub ros: crate::ros::node::RosConfig,
}

fn value(key: &'static str, value: impl ToString, why: &'static str) -> ConfigError {
    ConfigError::Value {
        key,
        value: value.to_string(),
        why,
    }
}

fn seconds(
    key: &'static str,
    s: f64,
    range: std::ops::RangeInclusive<f64>,
    why: &'static str,
) -> Result<Duration, ConfigError> {
    // Written so that NaN fails.
    if range.contains(&s) {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(value(key, s, why))
    }
}

/// A robot name as the fleet carries it.
pub fn check_robot(name: &str) -> Result<(), ConfigError> {
    let ok = !name.is_empty()
        && name.len() <= 32
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(value(
            "robot",
            format!("{name:?}"),
            "letters, digits, '-', '_' and '.', 1 to 32 of them",
        ))
    }
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| {
            h.trim()
                .chars()
                .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
                .take(32)
                .collect()
        })
        .ok()
        .filter(|h: &String| !h.is_empty())
        .unwrap_or_else(|| "robot".into())
}

impl BridgeConfig {
    /// The defaults (as [`DOCUMENTED`] lists them).
    pub fn defaults() -> Result<BridgeConfig, ConfigError> {
        BridgeConfig::from_toml(Path::new("(defaults)"), "")
    }

    /// Reads and validates a file.
    pub fn load(path: &Path) -> Result<BridgeConfig, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        BridgeConfig::from_toml(path, &text)
    }

    /// Parses and validates TOML text (`path` names it in errors).
    pub fn from_toml(path: &Path, text: &str) -> Result<BridgeConfig, ConfigError> {
        let file: File = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let robot = if file.robot.is_empty() {
            host_name()
        } else {
            file.robot
        };
        check_robot(&robot)?;
        if !matches!(file.zenoh.mode.as_str(), "peer" | "client") {
            return Err(value(
                "zenoh.mode",
                format!("{:?}", file.zenoh.mode),
                "\"peer\" or \"client\"",
            ));
        }
        for (key, endpoints) in [
            ("zenoh.connect", &file.zenoh.connect),
            ("zenoh.listen", &file.zenoh.listen),
        ] {
            if let Some(bad) = endpoints
                .iter()
                .find(|e| !e.contains('/') || e.contains(char::is_whitespace))
            {
                return Err(value(
                    key,
                    format!("{bad:?}"),
                    "Zenoh endpoints such as \"tcp/127.0.0.1:7447\"",
                ));
            }
        }
        let key = file.fleet.key.trim_matches('/').to_string();
        if key.is_empty() || key.contains(['*', '$', '?', '#']) || key.split('/').any(str::is_empty) {
            return Err(value(
                "fleet.key",
                format!("{:?}", file.fleet.key),
                "a key expression without wildcards, such as \"inhand/fleet\"",
            ));
        }
        let ros = &file.ros;
        if !(0..=232).contains(&ros.domain_id) {
            return Err(value("ros.domain_id", ros.domain_id, "a ROS_DOMAIN_ID, 0-232"));
        }
        let name_ok = |s: &str| s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        let ns = ros.namespace.trim_end_matches('/');
        if !(ns.is_empty() || ns.starts_with('/') && ns[1..].split('/').all(|p| !p.is_empty() && name_ok(p)))
        {
            return Err(value(
                "ros.namespace",
                format!("{:?}", ros.namespace),
                "a ROS namespace such as \"/inhand\" (or \"\")",
            ));
        }
        if ros.node_name.is_empty()
            || !name_ok(&ros.node_name)
            || ros.node_name.starts_with(|c: char| c.is_ascii_digit())
        {
            return Err(value(
                "ros.node_name",
                format!("{:?}", ros.node_name),
                "a ROS node name: letters, digits and '_', not starting with a digit",
            ));
        }
        Ok(BridgeConfig {
            ros: crate::ros::node::RosConfig {
                enabled: ros.enabled,
                domain_id: ros.domain_id as u32,
                namespace: ns.to_string(),
                node_name: ros.node_name.clone(),
            },
            service_prefix: file.service_prefix,
            robot,
            zenoh: ZenohConfig {
                mode: file.zenoh.mode,
                connect: file.zenoh.connect,
                listen: file.zenoh.listen,
                multicast_scouting: file.zenoh.multicast_scouting,
                config_file: (!file.zenoh.config_file.is_empty())
                    .then(|| PathBuf::from(file.zenoh.config_file)),
            },
            fleet: FleetConfig {
                enabled: file.fleet.enabled,
                key,
                publish_interval: seconds(
                    "fleet.publish_interval_s",
                    file.fleet.publish_interval_s,
                    0.05..=3600.0,
                    "seconds in 0.05-3600",
                )?,
                resync_interval: seconds(
                    "fleet.resync_interval_s",
                    file.fleet.resync_interval_s,
                    1.0..=86400.0,
                    "seconds in 1-86400",
                )?,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_configuration_is_the_default() {
        let documented = BridgeConfig::from_toml(Path::new("doc"), DOCUMENTED).unwrap();
        assert_eq!(documented, BridgeConfig::defaults().unwrap());
        assert_eq!(documented.fleet.publish_interval, Duration::from_secs(1));
        assert!(documented.zenoh.multicast_scouting);
    }

    #[test]
    fn bad_values_name_the_key_and_the_value() {
        let cases = [
            ("robot = \"a b\"", "robot = \"a b\": letters"),
            ("[zenoh]\nmode = \"router\"", "zenoh.mode = \"router\""),
            (
                "[zenoh]\nconnect = [\"127.0.0.1\"]",
                "zenoh.connect = \"127.0.0.1\"",
            ),
            (
                "[fleet]\npublish_interval_s = nan",
                "fleet.publish_interval_s = NaN",
            ),
            (
                "[fleet]\nresync_interval_s = 0.5",
                "fleet.resync_interval_s = 0.5",
            ),
            ("[fleet]\nkey = \"inhand/*\"", "fleet.key = \"inhand/*\""),
            ("[ros]\ndomain_id = 300", "ros.domain_id = 300"),
            ("[ros]\nnamespace = \"inhand\"", "ros.namespace = \"inhand\""),
            ("[ros]\nnode_name = \"in-hand\"", "ros.node_name = \"in-hand\""),
        ];
        for (text, expected) in cases {
            let e = BridgeConfig::from_toml(Path::new("t.toml"), text)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(expected), "{text}: {e}");
        }
        let e = BridgeConfig::from_toml(Path::new("t.toml"), "colour = 1")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.toml: ") && e.contains("colour"), "{e}");
    }
}
