//! Settings files: every setting of a capture as TOML, read back to the same capture.
//!
//! **In:** a `.toml` file holding any part of [`PipelineConfig`] (missing keys keep their documented
//! defaults). **Out:** the [`PipelineConfig`], checked: an unknown key is an error naming the file and the
//! key, and a value out of its documented range is an error naming the setting. [`to_toml`] writes the full
//! effective settings in the same form (`gaitcap capture --print-config`).

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::pipeline::PipelineConfig;

/// Settings that cannot be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("cannot read the settings file {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not TOML of the settings' shape (an unknown key, a value of the wrong type).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong and where (names the key).
        message: String,
    },
    /// A setting is outside its range.
    #[error("setting `{key}` is {value}: {reason}")]
    Range {
        /// The setting, as its TOML key path (`global.lag_s`).
        key: String,
        /// The value given.
        value: String,
        /// What it must be.
        reason: String,
    },
}

/// Reads settings from a TOML file; keys it does not hold keep their defaults.
///
/// # Errors
/// [`ConfigError::Read`], or [`ConfigError::Parse`] naming the file and an unknown key or a setting out of
/// range.
pub fn read(path: &Path) -> Result<PipelineConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    // Every problem of the file is told with its name.
    from_toml(&text).map_err(|e| ConfigError::Parse {
        path: path.to_path_buf(),
        message: match e {
            ConfigError::Parse { message, .. } => message,
            other => other.to_string(),
        },
    })
}

/// Parses settings from TOML text (see [`read`]); a parse error carries no file name.
///
/// # Errors
/// [`ConfigError::Parse`] or [`ConfigError::Range`].
pub fn from_toml(text: &str) -> Result<PipelineConfig, ConfigError> {
    let cfg: PipelineConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: PathBuf::new(),
        message: e.to_string().trim_end().to_string(),
    })?;
    cfg.validate()?;
    Ok(cfg)
}

/// The full settings as TOML, every key written, that [`from_toml`] reads back to the same settings.
///
/// # Errors
/// Never for the settings gaitcap has (all are plain numbers, flags and tables); the TOML encoder's error
/// otherwise.
pub fn to_toml(cfg: &PipelineConfig) -> Result<String, toml::ser::Error> {
    toml::to_string(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_settings_read_back_to_the_same_settings() {
        let mut cfg = PipelineConfig {
            height_m: 1.62,
            ..PipelineConfig::default()
        };
        cfg.global.lag_s *= 1.5;
        let text = to_toml(&cfg).unwrap();
        assert_eq!(from_toml(&text).unwrap(), cfg);
        assert_eq!(from_toml("").unwrap(), PipelineConfig::default());
    }

    #[test]
    fn unknown_keys_and_values_out_of_range_are_refused() {
        let e = from_toml("[global]\nlag = 2\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `lag`"), "{e}");
        let e = from_toml("height_m = 7\n").unwrap_err();
        assert!(e.to_string().contains("setting `height_m` is 7"), "{e}");
        let e = from_toml("[global]\nlag_s = -1.0\n").unwrap_err();
        assert!(e.to_string().contains("`global.lag_s` is -1"), "{e}");
    }
}
