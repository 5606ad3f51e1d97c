//! Frames: one message is one line of JSON. [`encode`] writes one; a [`Decoder`] cuts a
//! byte stream into messages and never panics, whatever the bytes: a line that is not
//! JSON, not a message, or longer than [`MAX_FRAME`] is an error, after which the
//! connection is closed (the host never resynchronises with a client that sent garbage).

use std::io::{self, Read};

use serde::de::DeserializeOwned;
use serde::Serialize;
use thiserror::Error;

use super::protocol::MAX_FRAME;

/// Why a stream could not be read as messages.
#[derive(Debug, Error)]
pub enum FrameError {
    #[error("a message longer than {MAX_FRAME} bytes")]
    TooLong,
    #[error("not a message: {0}")]
    Invalid(String),
    #[error("the connection ended in the middle of a message")]
    Truncated,
    #[error("{0}")]
    Io(#[from] io::Error),
}

/// One message as a line: compact JSON (which never contains a raw newline) and `\n`.
pub fn encode<T: Serialize>(message: &T) -> Vec<u8> {
    let mut line = serde_json::to_vec(message).expect("messages are plain data");
    line.push(b'\n');
    line
}

/// Bytes in, messages out.
#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8>,
    /// How far `buf` is known to hold no newline.
    scanned: usize,
}

impl Decoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends bytes read from the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Whether part of a message is waiting for the rest.
    pub fn partial(&self) -> bool {
        !self.buf.is_empty()
    }

    /// The next whole message, `None` if the bytes so far hold none. An error is final.
    pub fn message<T: DeserializeOwned>(&mut self) -> Result<Option<T>, FrameError> {
        let Some(at) = self.buf[self.scanned..].iter().position(|&b| b == b'\n') else {
            self.scanned = self.buf.len();
            return if self.buf.len() > MAX_FRAME {
                Err(FrameError::TooLong)
            } else {
                Ok(None)
            };
        };
        let end = self.scanned + at;
        if end > MAX_FRAME {
            return Err(FrameError::TooLong);
        }
        let line: Vec<u8> = self.buf.drain(..=end).collect();
        self.scanned = 0;
        serde_json::from_slice(&line[..end])
            .map(Some)
            .map_err(|e| FrameError::Invalid(e.to_string()))
    }

    /// Reads from `stream` until a whole message has arrived: `Ok(None)` when the stream
    /// ends cleanly between messages.
    pub fn read<T: DeserializeOwned>(
        &mut self,
        stream: &mut impl Read,
    ) -> Result<Option<T>, FrameError> {
        let mut chunk = [0u8; 8192];
        loop {
            if let Some(message) = self.message()? {
                return Ok(Some(message));
            }
            match stream.read(&mut chunk) {
                Ok(0) if self.partial() => return Err(FrameError::Truncated),
                Ok(0) => return Ok(None),
                Ok(n) => self.push(&chunk[..n]),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::protocol::{ToHost, Want, VERSION};

    #[test]
    fn messages_split_anywhere_come_out_whole_and_in_order() {
        let hello = ToHost::Hello {
            version: VERSION,
            want: Want::List,
        };
        let mut bytes = encode(&hello);
        bytes.extend(encode(&ToHost::Bye));
        for cut in 0..bytes.len() {
            let mut d = Decoder::new();
            d.push(&bytes[..cut]);
            let mut got: Vec<ToHost> = Vec::new();
            while let Some(m) = d.message().unwrap() {
                got.push(m);
            }
            d.push(&bytes[cut..]);
            while let Some(m) = d.message().unwrap() {
                got.push(m);
            }
            assert_eq!(got, vec![hello.clone(), ToHost::Bye], "cut at {cut}");
            assert!(!d.partial());
        }
    }

    #[test]
    fn garbage_an_unknown_message_and_an_oversized_frame_are_errors() {
        let mut d = Decoder::new();
        d.push(b"{\"type\":\"launch\"}\n");
        assert!(matches!(d.message::<ToHost>(), Err(FrameError::Invalid(_))));
        let mut d = Decoder::new();
        d.push(b"\xff\xfe not json\n");
        assert!(matches!(d.message::<ToHost>(), Err(FrameError::Invalid(_))));
        let mut d = Decoder::new();
        d.push(&vec![b' '; MAX_FRAME + 1]);
        assert!(matches!(d.message::<ToHost>(), Err(FrameError::TooLong)));
        // A frame of exactly the limit is read (here: spaces then a message).
        let mut d = Decoder::new();
        let msg = b"{\"type\":\"bye\"}";
        d.push(&vec![b' '; MAX_FRAME - msg.len()]);
        d.push(msg);
        d.push(b"\n");
        assert_eq!(d.message::<ToHost>().unwrap(), Some(ToHost::Bye));
    }

    #[test]
    fn a_stream_that_stops_mid_message_is_truncated() {
        let mut d = Decoder::new();
        let mut half: &[u8] = b"{\"type\":\"by";
        assert!(matches!(
            d.read::<ToHost>(&mut half),
            Err(FrameError::Truncated)
        ));
        let mut empty: &[u8] = b"";
        assert!(Decoder::new().read::<ToHost>(&mut empty).unwrap().is_none());
    }
}
