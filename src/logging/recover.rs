//! Recovery of a recording cut short (`kill -9`, power loss): every record up to the last
//! complete chunk is copied into a new, properly finished MCAP file.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::Record;

use super::recorder::mcap_options;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecoverError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Mcap { path: PathBuf, message: String },
}

/// What a recovery kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    pub messages: u64,
    pub metadata_records: u64,
    /// Why reading stopped early, or `None` when the input was complete.
    pub cut_short_by: Option<String>,
}

/// Copies every readable record of `input` into the new file `output`.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    copy_recording(input, output, |_| {})
}

/// Copies every readable record of `input` into the new file `output`, passing each metadata
/// record through `edit_metadata` on the way.
// Long: one match over MCAP's record kinds, copying each readable one through the writer's
// matching call; a damaged tail ends the loop, not the copy.
pub fn copy_recording(
    input: &Path,
    output: &Path,
    mut edit_metadata: impl FnMut(&mut mcap::records::Metadata),
) -> Result<Recovered, RecoverError> {
    let bytes = std::fs::read(input).map_err(|source| RecoverError::Io {
        path: input.to_owned(),
        source,
    })?;
    let out_error = |e: mcap::McapError| RecoverError::Mcap {
        path: output.to_owned(),
        message: e.to_string(),
    };
    let file = File::create(output).map_err(|source| RecoverError::Io {
        path: output.to_owned(),
        source,
    })?;
    let mut writer = mcap_options()
        .create(BufWriter::new(file))
        .map_err(out_error)?;
    let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| RecoverError::Mcap {
        path: input.to_owned(),
        message: format!("not an MCAP file: {e}"),
    })?;
    let mut schemas = HashMap::new();
    let mut channels = HashMap::new();
    let mut recovered = Recovered {
        messages: 0,
        metadata_records: 0,
        cut_short_by: None,
    };
    for record in records {
        let record = match record {
            Ok(record) => record,
            Err(e) => {
                recovered.cut_short_by = Some(e.to_string());
                break;
            }
        };
        match record {
            Record::Schema { header, data } => {
                let id = writer
                    .add_schema(&header.name, &header.encoding, &data)
                    .map_err(out_error)?;
                schemas.insert(header.id, id);
            }
            Record::Channel(channel) => {
                let schema = schemas.get(&channel.schema_id).copied().unwrap_or(0);
                let id = writer
                    .add_channel(
                        schema,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )
                    .map_err(out_error)?;
                channels.insert(channel.id, id);
            }
            Record::Message { header, data } => {
                if let Some(&channel_id) = channels.get(&header.channel_id) {
                    let header = mcap::records::MessageHeader {
                        channel_id,
                        ..header
                    };
                    writer
                        .write_to_known_channel(&header, &data)
                        .map_err(out_error)?;
                    recovered.messages += 1;
                }
            }
            Record::Metadata(mut metadata) => {
                edit_metadata(&mut metadata);
                writer.write_metadata(&metadata).map_err(out_error)?;
                recovered.metadata_records += 1;
            }
            _ => {}
        }
    }
    writer.finish().map_err(out_error)?;
    Ok(recovered)
}
