//! Property tests of the status-packet decoder (the bytes come from outside: a serial line):
//! it never panics and accounts for every byte, whatever it is fed and however it is split; a
//! good packet among garbage comes out intact.

use bica_hw::dynamixel::protocol::{Decoded, Decoder, ErrorBits, MAX_ID, Packet};
use proptest::prelude::*;

/// Feeds `bytes` in pieces of the given sizes (cycled), draining after each; returns what came
/// out and how many bytes it accounts for.
fn feed(bytes: &[u8], pieces: &[usize]) -> (Vec<Decoded>, usize) {
    let mut d = Decoder::new();
    let (mut out, mut at, mut k) = (Vec::new(), 0, 0);
    while at < bytes.len() {
        let n = pieces[k % pieces.len()].clamp(1, bytes.len() - at);
        k += 1;
        let mut piece = &bytes[at..at + n];
        while !piece.is_empty() {
            let took = d.push(piece);
            piece = &piece[took..];
            out.extend(std::iter::from_fn(|| d.decode()));
        }
        at += n;
    }
    let accounted = out
        .iter()
        .map(|d| match d {
            Decoded::Packet(r) => r.packet().as_bytes().len(),
            Decoded::BadChecksum { .. } => 1,
            Decoded::Garbage(n) => *n,
        })
        .sum::<usize>()
        + d.pending();
    (out, accounted)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn any_bytes_in_any_pieces_never_panic_and_every_byte_is_accounted_for(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        pieces in proptest::collection::vec(1usize..600, 1..8),
    ) {
        let (_, accounted) = feed(&bytes, &pieces);
        prop_assert_eq!(accounted, bytes.len());
    }

    #[test]
    fn header_heavy_noise_never_panics(
        bytes in proptest::collection::vec(prop_oneof![Just(0xFFu8), Just(0x00), Just(0x02), any::<u8>()], 0..2000),
        pieces in proptest::collection::vec(1usize..50, 1..8),
    ) {
        let (_, accounted) = feed(&bytes, &pieces);
        prop_assert_eq!(accounted, bytes.len());
    }

    #[test]
    fn a_status_packet_among_garbage_comes_out_intact(
        id in 0..=MAX_ID,
        error in any::<u8>(),
        params in proptest::collection::vec(any::<u8>(), 0..60),
        before in proptest::collection::vec(0u8..0xFF, 0..40),
        after in proptest::collection::vec(any::<u8>(), 0..40),
        pieces in proptest::collection::vec(1usize..20, 1..8),
    ) {
        // garbage before it holds no 0xFF, so nothing there can swallow its header
        let packet = Packet::status(id, ErrorBits(error), &params).unwrap();
        let mut bytes = before.clone();
        bytes.extend_from_slice(packet.as_bytes());
        bytes.extend_from_slice(&after);
        let (found, _) = feed(&bytes, &pieces);
        let first = found.iter().find_map(|d| match d {
            Decoded::Packet(r) => Some(*r),
            _ => None,
        });
        let first = first.expect("the packet");
        prop_assert_eq!(first.id(), id);
        prop_assert_eq!(first.error(), ErrorBits(error));
        prop_assert_eq!(first.params(), &params[..]);
    }
}
