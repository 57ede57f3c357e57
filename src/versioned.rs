//! The versioned JSON file every file the project writes is: a `format` tag,
//! a `version`, an optional `comment` and the body's own fields beside them,
//! e.g. `{"format": "mrpedal-damper-parameters", "version": 1, "comment": "...",
//! "command_unit": "V", "parameters": {...}}`.
//!
//! A body type names its format and version by implementing [`FileFormat`];
//! [`VersionedFile`] parses, loads and writes it with errors that name the
//! path, a format mismatch and a version newer than this build.

use std::fmt;
use std::marker::PhantomData;
use std::path::Path;

use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

/// A body that is stored as a versioned file.
pub trait FileFormat: Serialize + DeserializeOwned {
    /// The `format` tag, e.g. `mrpedal-parameters`.
    const FORMAT: &'static str;
    /// The version this build writes; it reads this one and older ones.
    const VERSION: u32;

    /// Checks the types cannot express (ranges, orderings); the error names the field.
    fn validate(&self) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        Ok(())
    }

    /// Rewrites the body fields of a file of an older `version` as this
    /// version's; a format that never changed keeps them as they are.
    fn upgrade(version: u32, body: JsonMap) -> Result<JsonMap, String> {
        let _ = version;
        Ok(body)
    }
}

/// A JSON object's fields.
pub type JsonMap = serde_json::Map<String, serde_json::Value>;

/// A versioned file with its body.
#[derive(Clone, Debug, PartialEq)]
pub struct VersionedFile<T> {
    /// The version the file was written with (older versions are read as they are).
    pub version: u32,
    pub comment: Option<String>,
    pub body: T,
}

/// Why a versioned file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum VersionedFileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a valid `{format}` file: {source}")]
    Json {
        path: String,
        format: &'static str,
        source: serde_json::Error,
    },
    #[error(
        "{path}: format is `{found}`, expected `{expected}` (a file written for something else?)"
    )]
    Format {
        path: String,
        found: String,
        expected: &'static str,
    },
    #[error(
        "{path}: version {found} is newer than this build understands ({supported}); update mrpedal"
    )]
    Version {
        path: String,
        found: u32,
        supported: u32,
    },
    #[error("{path}: {source}")]
    Invalid {
        path: String,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// What is read first: whether the rest is worth reading.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}

/// The written form: the header, then the body's fields flattened beside it.
#[derive(Serialize)]
struct Written<'a, T> {
    format: &'static str,
    version: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    comment: &'a Option<String>,
    #[serde(flatten)]
    body: &'a T,
}

impl<T: FileFormat> VersionedFile<T> {
    /// A file of this build's version.
    pub fn new(body: T, comment: Option<String>) -> Self {
        Self {
            version: T::VERSION,
            comment,
            body,
        }
    }

    /// Parses and validates a file's text; `path` only names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<Self, VersionedFileError> {
        let json = |source| VersionedFileError::Json {
            path: path.to_string(),
            format: T::FORMAT,
            source,
        };
        // Format and version first: a newer file's unknown fields are not the problem to report.
        let header: Header = serde_json::from_str(text).map_err(json)?;
        if header.format != T::FORMAT {
            return Err(VersionedFileError::Format {
                path: path.to_string(),
                found: header.format,
                expected: T::FORMAT,
            });
        }
        if header.version > T::VERSION {
            return Err(VersionedFileError::Version {
                path: path.to_string(),
                found: header.version,
                supported: T::VERSION,
            });
        }
        let (comment, body) = if header.version < T::VERSION {
            Self::read_upgraded(text, header.version, path)?
        } else {
            let mut deserializer = serde_json::Deserializer::from_str(text);
            deserializer
                .deserialize_map(FileVisitor::<T>(PhantomData))
                .and_then(|read| deserializer.end().map(|()| read))
                .map_err(json)?
        };
        body.validate()
            .map_err(|source| VersionedFileError::Invalid {
                path: path.to_string(),
                source,
            })?;
        Ok(Self {
            version: header.version,
            comment,
            body,
        })
    }

    /// The comment and body of a file of an older version, through [`FileFormat::upgrade`].
    fn read_upgraded(
        text: &str,
        version: u32,
        path: &str,
    ) -> Result<(Option<String>, T), VersionedFileError> {
        let json = |source| VersionedFileError::Json {
            path: path.to_string(),
            format: T::FORMAT,
            source,
        };
        let mut fields: JsonMap = serde_json::from_str(text).map_err(json)?;
        fields.remove("format");
        fields.remove("version");
        let comment = match fields.remove("comment") {
            Some(c) => serde_json::from_value(c).map_err(json)?,
            None => None,
        };
        let invalid = |reason: String| VersionedFileError::Invalid {
            path: path.to_string(),
            source: format!("version {version} file: {reason}").into(),
        };
        let body = T::upgrade(version, fields).map_err(invalid)?;
        let body = T::deserialize(serde_json::Value::Object(body)).map_err(json)?;
        Ok((comment, body))
    }

    /// Reads and parses a file.
    pub fn load(path: &Path) -> Result<Self, VersionedFileError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| VersionedFileError::Io {
            path: shown.clone(),
            source,
        })?;
        Self::parse(&text, &shown)
    }

    /// The file's text, pretty-printed; it is always written as this build's version.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(&Written {
            format: T::FORMAT,
            version: T::VERSION,
            comment: &self.comment,
            body: &self.body,
        })
    }
}

/// Reads the file's object: `format`, `version` and `comment` are taken out,
/// every other key goes to the body, which keeps its own `deny_unknown_fields`
/// and the parser's line and column in its errors (serde's `flatten` would lose both).
struct FileVisitor<T>(PhantomData<T>);

impl<'de, T: DeserializeOwned> Visitor<'de> for FileVisitor<T> {
    type Value = (Option<String>, T);

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let mut header = WithoutHeader { map, comment: None };
        let body = T::deserialize(de::value::MapAccessDeserializer::new(&mut header))?;
        Ok((header.comment, body))
    }
}

/// The file's map less the header keys.
struct WithoutHeader<A> {
    map: A,
    comment: Option<String>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for WithoutHeader<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Self::Error> {
        while let Some(key) = self.map.next_key::<String>()? {
            match key.as_str() {
                // Checked by the header pass.
                "format" | "version" => {
                    self.map.next_value::<de::IgnoredAny>()?;
                }
                "comment" => self.comment = self.map.next_value()?,
                _ => return seed.deserialize(key.into_deserializer()).map(Some),
            }
        }
        Ok(None)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, Self::Error> {
        self.map.next_value_seed(seed)
    }
}

/// A JSON document a command prints with `--json`: a `format` tag and a
/// `version`, then the body's fields, like the files; its JSON Schema comes
/// from the same type (`mrpedal schema`).
#[cfg(feature = "cli")]
pub trait Document: Serialize + schemars::JsonSchema {
    /// The `format` tag, e.g. `mrpedal-compare`.
    const FORMAT: &'static str;
    /// Raised whenever a field changes meaning or goes away (new fields keep it).
    const VERSION: u32;
}

/// The printed form of a [`Document`].
#[cfg(feature = "cli")]
#[derive(Serialize, schemars::JsonSchema)]
struct Printed<'a, T> {
    format: &'static str,
    version: u32,
    #[serde(flatten)]
    body: &'a T,
}

/// `body` as its document's pretty-printed JSON.
#[cfg(feature = "cli")]
pub fn document_json<T: Document>(body: &T) -> serde_json::Result<String> {
    serde_json::to_string_pretty(&Printed {
        format: T::FORMAT,
        version: T::VERSION,
        body,
    })
}

/// The JSON Schema (draft 2020-12) of `T`'s document: `format` and `version` are constants.
#[cfg(feature = "cli")]
pub fn document_schema<T: Document + 'static>() -> serde_json::Value {
    let mut schema = schemars::schema_for!(Printed<'static, T>).to_value();
    schema["title"] = T::FORMAT.into();
    schema["properties"]["format"] = serde_json::json!({ "const": T::FORMAT });
    schema["properties"]["version"] = serde_json::json!({ "const": T::VERSION });
    allow_null_numbers(&mut schema);
    schema
}

/// serde_json writes a number that could not be computed (NaN, ±∞) as
/// `null`: every `number` of the schema admits it.
#[cfg(feature = "cli")]
fn allow_null_numbers(node: &mut serde_json::Value) {
    use serde_json::Value;
    match node {
        Value::Object(map) => {
            if map.get("type") == Some(&Value::from("number")) {
                map.insert("type".into(), serde_json::json!(["number", "null"]));
            }
            map.values_mut().for_each(allow_null_numbers);
        }
        Value::Array(items) => items.iter_mut().for_each(allow_null_numbers),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Body {
        unit: String,
        parameters: Inner,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Inner {
        gain: f64,
        lag: f64,
    }

    impl Default for Inner {
        fn default() -> Self {
            Self {
                gain: 1.0,
                lag: 0.5,
            }
        }
    }

    impl FileFormat for Body {
        const FORMAT: &'static str = "test-file";
        const VERSION: u32 = 2;

        fn validate(&self) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
            if self.parameters.lag < 0.0 {
                return Err("parameters.lag must be >= 0".into());
            }
            Ok(())
        }
    }

    type File = VersionedFile<Body>;

    #[test]
    fn round_trips_with_the_body_beside_the_header() {
        let file = File::new(
            Body {
                unit: "V".into(),
                parameters: Inner {
                    gain: 3.0,
                    lag: 0.1,
                },
            },
            Some("fitted".into()),
        );
        let text = file.to_json().unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["format"], "test-file");
        assert_eq!(value["version"], 2);
        assert_eq!(value["unit"], "V");
        assert_eq!(File::parse(&text, "f.json").unwrap(), file);
        // An older version, no comment, defaults for what is missing.
        let old =
            r#"{"unit": "A", "version": 1, "format": "test-file", "parameters": {"gain": 2}}"#;
        let read = File::parse(old, "old.json").unwrap();
        assert_eq!((read.version, read.comment), (1, None));
        assert_eq!(read.body.parameters.lag, 0.5);
    }

    #[test]
    fn errors_name_the_path_and_the_problem() {
        let error = |text: &str| File::parse(text, "p.json").unwrap_err();
        let e = error(r#"{"format": "other", "version": 1}"#);
        assert!(matches!(e, VersionedFileError::Format { .. }), "{e}");
        assert!(e.to_string().contains("p.json") && e.to_string().contains("test-file"));
        let e = error(r#"{"format": "test-file", "version": 3, "new_field": 1}"#);
        assert!(
            matches!(e, VersionedFileError::Version { found: 3, .. }),
            "{e}"
        );
        let e = error(r#"{"format": "test-file", "version": 2, "unit": "A", "extra": 1}"#);
        assert!(e.to_string().contains("extra"), "{e}");
        let e = error(
            "{\"format\": \"test-file\", \"version\": 2, \"unit\": \"A\",\n \"parameters\": {\"gian\": 1}}",
        );
        let text = e.to_string();
        assert!(text.contains("gian") && text.contains("line 2"), "{text}");
        let e = error(
            r#"{"format": "test-file", "version": 2, "unit": "A", "parameters": {"lag": -1}}"#,
        );
        assert!(matches!(e, VersionedFileError::Invalid { .. }), "{e}");
        assert!(e.to_string().contains("parameters.lag"));
        let e = error("not json");
        assert!(e.to_string().contains("p.json"), "{e}");
        let e = File::load(Path::new("/nonexistent/p.json")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/p.json"), "{e}");
    }
}
