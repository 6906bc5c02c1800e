//! Dynamixel protocol 1.0, as the AX-12A speaks it: instruction packets out, status packets in.
//!
//! ```text
//! instruction  FF FF ID LEN INST PARAMS.. CHK     LEN = params + 2
//! status       FF FF ID LEN ERR  PARAMS.. CHK     CHK = !(ID + LEN + INST/ERR + sum(params))
//! ```
//!
//! Packets are built on the stack ([`Packet`]); incoming bytes go through a [`Decoder`], which
//! finds status packets in a stream that may hold garbage, packets split across reads, bad
//! checksums, and the echo of our own transmission (adapters on a half-duplex bus can hear
//! themselves). Nothing here allocates or panics, whatever the bytes.

/// The broadcast ID: every servo executes the instruction, none replies.
pub const BROADCAST: u8 = 0xFE;

/// The highest ID a servo can have.
pub const MAX_ID: u8 = 253;

/// The most parameter bytes a packet can carry (LEN is one byte and counts two more).
pub const MAX_PARAMS: usize = 253;

/// The longest packet on the wire: header, ID, LEN, instruction or error, parameters, checksum.
pub const MAX_PACKET: usize = 2 + 1 + 1 + 1 + MAX_PARAMS + 1;

/// The instructions of protocol 1.0 (the AX-12A has no sync or bulk read).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Instruction {
    /// Is the servo there? It replies with an empty status.
    Ping = 0x01,
    /// Read `length` bytes from `address`.
    Read = 0x02,
    /// Write bytes from `address` on.
    Write = 0x03,
    /// Write, but only on the next ACTION.
    RegWrite = 0x04,
    /// Carry out registered writes.
    Action = 0x05,
    /// Back to the factory control table (ID 1, 1 Mbps).
    Reset = 0x06,
    /// Write the same addresses of many servos in one broadcast packet.
    SyncWrite = 0x83,
}

impl Instruction {
    /// All of them.
    pub const ALL: [Instruction; 7] = [
        Instruction::Ping,
        Instruction::Read,
        Instruction::Write,
        Instruction::RegWrite,
        Instruction::Action,
        Instruction::Reset,
        Instruction::SyncWrite,
    ];

    /// The instruction with this code, if protocol 1.0 has one.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|i| *i as u8 == code)
    }

    /// Its name in the manual.
    pub fn name(self) -> &'static str {
        match self {
            Instruction::Ping => "PING",
            Instruction::Read => "READ",
            Instruction::Write => "WRITE",
            Instruction::RegWrite => "REG_WRITE",
            Instruction::Action => "ACTION",
            Instruction::Reset => "RESET",
            Instruction::SyncWrite => "SYNC_WRITE",
        }
    }
}

/// The error byte of a status packet: one bit per condition the servo reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ErrorBits(pub u8);

impl ErrorBits {
    /// The supply voltage is outside the configured range.
    pub const INPUT_VOLTAGE: ErrorBits = ErrorBits(0x01);
    /// A goal position outside the angle limits.
    pub const ANGLE_LIMIT: ErrorBits = ErrorBits(0x02);
    /// The internal temperature is above the limit.
    pub const OVERHEATING: ErrorBits = ErrorBits(0x04);
    /// A value out of its range.
    pub const RANGE: ErrorBits = ErrorBits(0x08);
    /// The instruction packet's checksum was wrong.
    pub const CHECKSUM: ErrorBits = ErrorBits(0x10);
    /// The load could not be held with the torque limit.
    pub const OVERLOAD: ErrorBits = ErrorBits(0x20);
    /// An undefined instruction, or ACTION without REG_WRITE.
    pub const INSTRUCTION: ErrorBits = ErrorBits(0x40);

    /// Every bit with its name.
    pub const NAMED: [(ErrorBits, &'static str); 7] = [
        (ErrorBits::INPUT_VOLTAGE, "input voltage"),
        (ErrorBits::ANGLE_LIMIT, "angle limit"),
        (ErrorBits::OVERHEATING, "overheating"),
        (ErrorBits::RANGE, "range"),
        (ErrorBits::CHECKSUM, "checksum"),
        (ErrorBits::OVERLOAD, "overload"),
        (ErrorBits::INSTRUCTION, "instruction"),
    ];

    /// No bit set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Whether every bit of `other` is set here.
    pub fn contains(self, other: ErrorBits) -> bool {
        self.0 & other.0 == other.0
    }

    /// Both sets of bits.
    pub fn union(self, other: ErrorBits) -> ErrorBits {
        ErrorBits(self.0 | other.0)
    }
}

impl std::fmt::Display for ErrorBits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_empty() {
            return f.write_str("no error");
        }
        let mut first = true;
        for (bit, name) in Self::NAMED {
            if self.contains(bit) {
                if !first {
                    f.write_str(", ")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        if self.0 & 0x80 != 0 {
            if !first {
                f.write_str(", ")?;
            }
            f.write_str("undefined bit 7")?;
        }
        Ok(())
    }
}

/// Why a packet could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// Not a servo ID (0-253) nor the broadcast ID.
    #[error("ID {0} is not a servo ID (0-253) nor broadcast (254)")]
    BadId(u8),
    /// More parameter bytes than LEN can count.
    #[error("{0} parameter bytes: a packet carries at most 253")]
    TooLong(usize),
    /// A sync write entry whose data is not the packet's length.
    #[error("sync write: ID {id} has {got} data bytes, the packet writes {expected}")]
    SyncEntry {
        /// The servo.
        id: u8,
        /// Its data's length.
        got: usize,
        /// The length every entry must have.
        expected: usize,
    },
}

/// The checksum of a packet: the low byte of the inverted sum of ID, LEN, the instruction (or
/// error) byte and the parameters.
pub fn checksum(id: u8, len: u8, code: u8, params: &[u8]) -> u8 {
    let sum = params
        .iter()
        .fold(u32::from(id) + u32::from(len) + u32::from(code), |s, &b| {
            s + u32::from(b)
        });
    !(sum as u8)
}

/// One packet, built on the stack.
#[derive(Clone, Copy)]
pub struct Packet {
    bytes: [u8; MAX_PACKET],
    len: usize,
}

impl std::fmt::Debug for Packet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Packet(")?;
        for (i, b) in self.as_bytes().iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            write!(f, "{b:02X}")?;
        }
        f.write_str(")")
    }
}

impl PartialEq for Packet {
    fn eq(&self, other: &Self) -> bool {
        self.as_bytes() == other.as_bytes()
    }
}

impl Eq for Packet {}

impl Packet {
    /// A packet to or from `id` with the instruction or error byte `code` and `params`.
    fn build(id: u8, code: u8, parts: &[&[u8]]) -> Result<Self, PacketError> {
        if id > MAX_ID && id != BROADCAST {
            return Err(PacketError::BadId(id));
        }
        let n: usize = parts.iter().map(|p| p.len()).sum();
        if n > MAX_PARAMS {
            return Err(PacketError::TooLong(n));
        }
        let mut bytes = [0u8; MAX_PACKET];
        bytes[..2].copy_from_slice(&[0xFF, 0xFF]);
        bytes[2] = id;
        bytes[3] = (n + 2) as u8;
        bytes[4] = code;
        let mut at = 5;
        for p in parts {
            bytes[at..at + p.len()].copy_from_slice(p);
            at += p.len();
        }
        bytes[at] = checksum(id, bytes[3], code, &bytes[5..at]);
        Ok(Self { bytes, len: at + 1 })
    }

    /// An instruction packet.
    pub fn instruction(
        id: u8,
        instruction: Instruction,
        params: &[u8],
    ) -> Result<Self, PacketError> {
        Self::build(id, instruction as u8, &[params])
    }

    /// PING `id`.
    pub fn ping(id: u8) -> Result<Self, PacketError> {
        Self::instruction(id, Instruction::Ping, &[])
    }

    /// READ `length` bytes of `id` from `address`.
    pub fn read(id: u8, address: u8, length: u8) -> Result<Self, PacketError> {
        Self::instruction(id, Instruction::Read, &[address, length])
    }

    /// WRITE `data` to `id` from `address` on.
    pub fn write(id: u8, address: u8, data: &[u8]) -> Result<Self, PacketError> {
        Self::build(id, Instruction::Write as u8, &[&[address], data])
    }

    /// REG_WRITE `data` to `id` from `address` on (carried out by the next ACTION).
    pub fn reg_write(id: u8, address: u8, data: &[u8]) -> Result<Self, PacketError> {
        Self::build(id, Instruction::RegWrite as u8, &[&[address], data])
    }

    /// ACTION: `id` (usually broadcast) carries out its registered write.
    pub fn action(id: u8) -> Result<Self, PacketError> {
        Self::instruction(id, Instruction::Action, &[])
    }

    /// RESET `id` to the factory control table.
    pub fn reset(id: u8) -> Result<Self, PacketError> {
        Self::instruction(id, Instruction::Reset, &[])
    }

    /// SYNC_WRITE: from `address` on, `length` bytes to each servo of `entries` (ID, data).
    pub fn sync_write(
        address: u8,
        length: u8,
        entries: &[(u8, &[u8])],
    ) -> Result<Self, PacketError> {
        let n = 2 + entries.len() * (1 + usize::from(length));
        if n > MAX_PARAMS {
            return Err(PacketError::TooLong(n));
        }
        let mut params = [0u8; MAX_PARAMS];
        params[..2].copy_from_slice(&[address, length]);
        let mut at = 2;
        for &(id, data) in entries {
            if id > MAX_ID {
                return Err(PacketError::BadId(id));
            }
            if data.len() != usize::from(length) {
                return Err(PacketError::SyncEntry {
                    id,
                    got: data.len(),
                    expected: usize::from(length),
                });
            }
            params[at] = id;
            params[at + 1..at + 1 + data.len()].copy_from_slice(data);
            at += 1 + data.len();
        }
        Self::instruction(BROADCAST, Instruction::SyncWrite, &params[..at])
    }

    /// A status packet, as a servo sends it (for the virtual bus and tests).
    pub fn status(id: u8, error: ErrorBits, params: &[u8]) -> Result<Self, PacketError> {
        Self::build(id, error.0, &[params])
    }

    /// The bytes to send.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    /// The ID byte.
    pub fn id(&self) -> u8 {
        self.bytes[2]
    }

    /// The instruction (or error) byte.
    pub fn code(&self) -> u8 {
        self.bytes[4]
    }

    /// The parameter bytes.
    pub fn params(&self) -> &[u8] {
        &self.bytes[5..self.len - 1]
    }

    /// Time on the wire at `baud` (10 bits per byte: start, 8 data, stop), in microseconds.
    pub fn wire_us(&self, baud: u32) -> f64 {
        wire_us(self.len, baud)
    }
}

/// Time on the wire of `bytes` bytes at `baud`, in microseconds.
pub fn wire_us(bytes: usize, baud: u32) -> f64 {
    bytes as f64 * 10.0 * 1e6 / f64::from(baud.max(1))
}

/// A packet that came in: a servo's status, or an echo of an instruction.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Received {
    packet: Packet,
}

impl std::fmt::Debug for Received {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Received({:?})", self.packet)
    }
}

impl Received {
    /// The servo it came from.
    pub fn id(&self) -> u8 {
        self.packet.id()
    }

    /// The error bits (for a status packet).
    pub fn error(&self) -> ErrorBits {
        ErrorBits(self.packet.code())
    }

    /// The parameters.
    pub fn params(&self) -> &[u8] {
        self.packet.params()
    }

    /// The whole packet.
    pub fn packet(&self) -> &Packet {
        &self.packet
    }

    /// Whether these are exactly the bytes of `sent` (an adapter echoing our transmission).
    pub fn is_echo_of(&self, sent: &Packet) -> bool {
        self.packet == *sent
    }
}

/// What the decoder found in the bytes so far.
// a packet is a stack value, as everywhere here: boxing it would allocate per reply
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decoded {
    /// A well-formed packet.
    Packet(Received),
    /// Bytes that were not part of any packet, dropped.
    Garbage(usize),
    /// A packet whose checksum did not match (the header byte is dropped and the search goes on
    /// from the next byte, so a good packet inside it is still found).
    BadChecksum {
        /// The ID it claimed.
        id: u8,
    },
}

/// Finds packets in a byte stream. Feed it with [`Decoder::push`], take packets with
/// [`Decoder::decode`]; it holds at most two packets' worth of bytes.
#[derive(Clone)]
pub struct Decoder {
    buf: [u8; 2 * MAX_PACKET],
    len: usize,
}

impl Default for Decoder {
    fn default() -> Self {
        Self {
            buf: [0; 2 * MAX_PACKET],
            len: 0,
        }
    }
}

impl std::fmt::Debug for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Decoder({} bytes held)", self.len)
    }
}

impl Decoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends as many of `bytes` as fit; returns how many were taken (take packets with
    /// [`Decoder::decode`] and push the rest).
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        let n = bytes.len().min(self.buf.len() - self.len);
        self.buf[self.len..self.len + n].copy_from_slice(&bytes[..n]);
        self.len += n;
        n
    }

    /// Bytes held, not yet decoded.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Forgets the bytes held (after a timeout, so that a half packet does not linger).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    fn drop_front(&mut self, n: usize) {
        self.buf.copy_within(n..self.len, 0);
        self.len -= n;
    }

    /// The next thing found, or `None` when more bytes are needed.
    pub fn decode(&mut self) -> Option<Decoded> {
        // the header: FF FF, then an ID that is not FF (a run of FFs is one header)
        let start = (0..self.len)
            .find(|&i| self.buf[i] == 0xFF && (i + 1 == self.len || self.buf[i + 1] == 0xFF));
        let skip = match start {
            Some(i) => i,
            None => self.len,
        };
        let mut skip = skip;
        while skip + 2 < self.len && self.buf[skip + 2] == 0xFF {
            skip += 1;
        }
        if skip > 0 {
            self.drop_front(skip);
            return Some(Decoded::Garbage(skip));
        }
        if self.len < 4 {
            return None;
        }
        let (id, len) = (self.buf[2], self.buf[3]);
        if len < 2 {
            // no room for the code and the checksum: not a header after all
            self.drop_front(1);
            return Some(Decoded::Garbage(1));
        }
        let total = 4 + usize::from(len);
        if self.len < total {
            return None;
        }
        let (code, params, chk) = (self.buf[4], &self.buf[5..total - 1], self.buf[total - 1]);
        if checksum(id, len, code, params) != chk {
            self.drop_front(1);
            return Some(Decoded::BadChecksum { id });
        }
        let mut bytes = [0u8; MAX_PACKET];
        bytes[..total].copy_from_slice(&self.buf[..total]);
        self.drop_front(total);
        Some(Decoded::Packet(Received {
            packet: Packet { bytes, len: total },
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace()
            .map(|b| u8::from_str_radix(b, 16).unwrap())
            .collect()
    }

    fn all(d: &mut Decoder) -> Vec<Decoded> {
        std::iter::from_fn(|| d.decode()).collect()
    }

    #[test]
    fn the_manuals_write_example_encodes_to_its_bytes() {
        // AX-12A manual: give the one connected servo ID 1, by broadcast (address 3)
        let p = Packet::write(BROADCAST, 0x03, &[0x01]).unwrap();
        assert_eq!(p.as_bytes(), hex("FF FF FE 04 03 03 01 F6"));
        // and the issue's example, with its second parameter: LEN 5, CHK DC
        let p = Packet::write(1, 0x0C, &[0x64, 0xAA]).unwrap();
        assert_eq!(p.as_bytes(), hex("FF FF 01 05 03 0C 64 AA DC"));
        assert_eq!(p.id(), 1);
        assert_eq!(p.code(), Instruction::Write as u8);
        assert_eq!(p.params(), [0x0C, 0x64, 0xAA]);
        // 9 bytes at 1 Mbps: 90 us on the wire
        assert_eq!(p.wire_us(1_000_000), 90.0);
    }

    #[test]
    fn every_instruction_encodes_as_the_manual_lays_it_out() {
        // PING ID 1: FF FF 01 02 01 FB
        assert_eq!(
            Packet::ping(1).unwrap().as_bytes(),
            hex("FF FF 01 02 01 FB")
        );
        // READ ID 1, internal temperature (0x2B), 1 byte: FF FF 01 04 02 2B 01 CC
        assert_eq!(
            Packet::read(1, 0x2B, 1).unwrap().as_bytes(),
            hex("FF FF 01 04 02 2B 01 CC")
        );
        // REG_WRITE and ACTION (broadcast): FF FF FE 02 05 FA
        let r = Packet::reg_write(1, 0x1E, &[0x00, 0x02]).unwrap();
        assert_eq!(r.code(), 0x04);
        assert_eq!(r.params(), [0x1E, 0x00, 0x02]);
        assert_eq!(
            Packet::action(BROADCAST).unwrap().as_bytes(),
            hex("FF FF FE 02 05 FA")
        );
        // RESET ID 0: FF FF 00 02 06 F7
        assert_eq!(
            Packet::reset(0).unwrap().as_bytes(),
            hex("FF FF 00 02 06 F7")
        );
        // SYNC_WRITE, the manual's example: goal position and speed of IDs 0-3
        let entries: [(u8, &[u8]); 4] = [
            (0, &[0x10, 0x00, 0x50, 0x01]),
            (1, &[0x20, 0x02, 0x60, 0x03]),
            (2, &[0x30, 0x00, 0x70, 0x01]),
            (3, &[0x20, 0x02, 0x80, 0x03]),
        ];
        let s = Packet::sync_write(0x1E, 4, &entries).unwrap();
        assert_eq!(
            s.as_bytes(),
            hex(
                "FF FF FE 18 83 1E 04 00 10 00 50 01 01 20 02 60 03 02 30 00 70 01 \
                 03 20 02 80 03 12"
            )
        );
        for i in Instruction::ALL {
            assert_eq!(Instruction::from_code(i as u8), Some(i), "{}", i.name());
        }
        assert_eq!(Instruction::from_code(0x07), None);
    }

    #[test]
    fn bad_packets_are_refused_with_the_reason() {
        assert_eq!(Packet::ping(254 + 1).unwrap_err(), PacketError::BadId(255));
        assert!(Packet::ping(BROADCAST).is_ok());
        assert_eq!(
            Packet::write(1, 0, &[0; 253]).unwrap_err(),
            PacketError::TooLong(254)
        );
        let e = Packet::sync_write(30, 2, &[(1, &[0, 0]), (2, &[0])]).unwrap_err();
        assert_eq!(
            e,
            PacketError::SyncEntry {
                id: 2,
                got: 1,
                expected: 2
            }
        );
        assert!(e.to_string().contains("ID 2"));
        assert_eq!(
            Packet::sync_write(30, 2, &[(BROADCAST, &[0, 0])]).unwrap_err(),
            PacketError::BadId(BROADCAST)
        );
    }

    #[test]
    fn a_status_packet_decodes_with_its_error_bits() {
        // the manual's reply to a temperature read: 32 degrees, no error
        let mut d = Decoder::new();
        d.push(&hex("FF FF 01 03 00 20 DB"));
        let Some(Decoded::Packet(r)) = d.decode() else {
            panic!("a packet")
        };
        assert_eq!(
            (r.id(), r.error(), r.params()),
            (1, ErrorBits(0), &[0x20][..])
        );
        assert_eq!(d.decode(), None);
        // each error bit by name, and several at once
        for (bit, name) in ErrorBits::NAMED {
            let p = Packet::status(7, bit, &[]).unwrap();
            d.push(p.as_bytes());
            let Some(Decoded::Packet(r)) = d.decode() else {
                panic!("a packet")
            };
            assert!(r.error().contains(bit));
            assert_eq!(r.error().to_string(), name);
        }
        let both = ErrorBits::OVERLOAD.union(ErrorBits::OVERHEATING);
        assert_eq!(both.to_string(), "overheating, overload");
        assert_eq!(ErrorBits(0).to_string(), "no error");
    }

    #[test]
    fn garbage_split_packets_bad_checksums_and_echoes_are_sorted_out() {
        let sent = Packet::read(3, 36, 2).unwrap();
        let reply = Packet::status(3, ErrorBits(0), &[0x00, 0x02]).unwrap();
        let mut corrupt = reply;
        corrupt.bytes[5] ^= 0x40;
        let mut stream = vec![0x00, 0x13, 0xFF];
        stream.extend_from_slice(sent.as_bytes()); // the adapter's echo
        stream.extend_from_slice(corrupt.as_bytes());
        stream.extend_from_slice(&[0xFF, 0xFF, 0xFF]); // a longer header
        stream.extend_from_slice(&reply.as_bytes()[2..]);
        // fed in one piece or a byte at a time: the same packets and checksum failures, and
        // every byte accounted for
        let summary = |found: &[Decoded]| {
            let (mut packets, mut bad, mut bytes) = (Vec::new(), Vec::new(), 0);
            for d in found {
                match d {
                    Decoded::Packet(r) => {
                        bytes += r.packet().as_bytes().len();
                        packets.push(*r);
                    }
                    Decoded::BadChecksum { id } => {
                        bytes += 1;
                        bad.push(*id);
                    }
                    Decoded::Garbage(n) => bytes += n,
                }
            }
            (packets, bad, bytes)
        };
        let mut whole = Decoder::new();
        whole.push(&stream);
        let at_once = summary(&all(&mut whole));
        let mut split = Decoder::new();
        let mut found = Vec::new();
        for b in &stream {
            split.push(&[*b]);
            found.extend(all(&mut split));
        }
        assert_eq!(at_once, summary(&found));
        let (packets, bad, bytes) = at_once;
        assert_eq!(bytes, stream.len());
        assert_eq!(packets.len(), 2, "{packets:?}");
        assert!(packets[0].is_echo_of(&sent));
        assert!(!packets[1].is_echo_of(&sent));
        assert_eq!(packets[1].params(), [0x00, 0x02]);
        assert_eq!(bad, [3]);
        assert_eq!(whole.pending(), 0);
    }
}
