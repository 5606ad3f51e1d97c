//! The live protocol's decoder over arbitrary bytes: it never panics, every error is final
//! for the stream, and a valid stream cut into arbitrary pieces decodes to the same
//! messages in order.

use proptest::prelude::*;
use tomteach::live::frame::{encode, Decoder, FrameError};
use tomteach::live::protocol::{Action, ToHost, Want, MAX_FRAME, VERSION};
use tomteach::sim::session::{Given, Preference};

fn message() -> impl Strategy<Value = ToHost> {
    prop_oneof![
        Just(ToHost::Bye),
        Just(ToHost::Hello {
            version: VERSION,
            want: Want::List
        }),
        ("[A-Za-z\\\\\"\n é]{0,12}", any::<bool>()).prop_map(|(seat, take_over)| {
            ToHost::Hello {
                version: VERSION,
                want: Want::Seat { seat, take_over },
            }
        }),
        (0usize..40, any::<Option<u64>>(), any::<Option<usize>>()).prop_map(
            |(index, response_ms, round)| ToHost::Act {
                action: Action::Pick {
                    index,
                    preference: Preference::CantTell,
                    response_ms,
                    given: Given {
                        round,
                        after_reconnect: false,
                    },
                },
            }
        ),
        prop::collection::vec(-1.0f64..1.0, 0..8).prop_map(|direction| ToHost::Act {
            action: Action::Score { direction },
        }),
    ]
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(
        chunks in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..300), 0..12)
    ) {
        let mut d = Decoder::new();
        'stream: for chunk in &chunks {
            d.push(chunk);
            loop {
                match d.message::<ToHost>() {
                    Ok(Some(_)) => {}
                    Ok(None) => break,
                    Err(FrameError::Invalid(_) | FrameError::TooLong) => break 'stream,
                    Err(e) => prop_assert!(false, "unexpected error {e}"),
                }
            }
        }
    }

    #[test]
    fn messages_cut_anywhere_decode_whole(
        messages in prop::collection::vec(message(), 1..6),
        cuts in prop::collection::vec(any::<prop::sample::Index>(), 0..6),
    ) {
        let bytes: Vec<u8> = messages.iter().flat_map(encode).collect();
        let mut at: Vec<usize> = cuts.iter().map(|i| i.index(bytes.len() + 1)).collect();
        at.push(0);
        at.push(bytes.len());
        at.sort_unstable();
        let mut d = Decoder::new();
        let mut got = Vec::new();
        for w in at.windows(2) {
            d.push(&bytes[w[0]..w[1]]);
            while let Some(m) = d.message::<ToHost>().unwrap() {
                got.push(m);
            }
        }
        prop_assert_eq!(got, messages);
        prop_assert!(!d.partial());
    }
}

#[test]
fn a_frame_over_the_limit_is_refused_before_its_newline_arrives() {
    let mut d = Decoder::new();
    let mut sent = 0;
    let chunk = vec![b'['; 64 * 1024];
    let err = loop {
        d.push(&chunk);
        sent += chunk.len();
        match d.message::<ToHost>() {
            Ok(None) => assert!(sent <= MAX_FRAME, "buffered past the limit"),
            Ok(Some(_)) => panic!("no message in brackets"),
            Err(e) => break e,
        }
    };
    assert!(matches!(err, FrameError::TooLong), "{err}");
    assert!(sent <= MAX_FRAME + chunk.len());
}
