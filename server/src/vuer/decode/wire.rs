//! A checked, allocation-free msgpack reader over a borrowed frame.
//!
//! The decoder walks the frame once, reading each item's head and borrowing strings in
//! place; values it has no use for are skipped without being built. Every read checks bounds
//! and nesting, so hostile input ends in a [`WireError`], never a panic or an allocation.

/// The frame is not a well-formed msgpack value (truncated, or nested too deeply).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WireError(pub &'static str);

pub type Wire<T> = Result<T, WireError>;

/// Nesting budget of the root item, in rmpv's units (`read_value_with_max_depth(16)`), which
/// the reference decoder used; kept so that both accept exactly the same frames. An item at
/// nesting level k has `MAX_DEPTH − 2k` units; a scalar needs 1, bin and containers 2, str and
/// ext 3. So no item sits deeper than level 7, which also bounds [`Cursor::skip`]'s recursion.
const MAX_DEPTH: i32 = 16;

/// One item's head. Strings, bins and exts are complete (their payload consumed); arrays and
/// maps carry their length, and their children follow in the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Item<'a> {
    /// `nil`, and the reserved marker 0xc1, which rmpv also reads as nil.
    Nil,
    Bool(bool),
    Uint(u64),
    /// A negative integer, or a non-negative one sent with a signed marker.
    Int(i64),
    F32(f32),
    F64(f64),
    /// Raw bytes; they are not necessarily UTF-8.
    Str(&'a [u8]),
    Bin,
    Ext(i8),
    Array(u32),
    Map(u32),
}

impl Item<'_> {
    /// `nil` and msgpackr's `undefined` (an ext of type 0) both mean "not sent".
    pub fn is_absent(&self) -> bool {
        matches!(self, Item::Nil | Item::Ext(0))
    }

    /// Ints are accepted where floats are meant (msgpackr writes integral numbers as ints).
    pub fn number(&self) -> Option<f64> {
        match *self {
            Item::F64(x) => Some(x),
            Item::F32(x) => Some(f64::from(x)),
            Item::Uint(u) => Some(u as f64),
            Item::Int(i) => Some(i as f64),
            _ => None,
        }
    }

    /// Children of a container head: 0 for anything else. Map entries count twice.
    fn children(&self) -> u64 {
        match *self {
            Item::Array(n) => u64::from(n),
            Item::Map(n) => 2 * u64::from(n),
            _ => 0,
        }
    }
}

/// A read position in one frame.
pub struct Cursor<'a> {
    /// The unread rest of the frame.
    rest: &'a [u8],
    /// The frame's length, so that positions can be reported.
    len: usize,
}

const TRUNCATED: WireError = WireError("truncated");

impl<'a> Cursor<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Cursor { rest: buf, len: buf.len() }
    }

    /// A cursor at `pos` of `buf` (the end when `pos` is past it).
    pub fn at(buf: &'a [u8], pos: usize) -> Self {
        Cursor { rest: buf.get(pos..).unwrap_or_default(), len: buf.len() }
    }

    pub fn pos(&self) -> usize {
        self.len - self.rest.len()
    }

    pub fn remaining(&self) -> usize {
        self.rest.len()
    }

    #[inline]
    fn take(&mut self, n: usize) -> Wire<&'a [u8]> {
        let (s, tail) = self.rest.split_at_checked(n).ok_or(TRUNCATED)?;
        self.rest = tail;
        Ok(s)
    }

    #[inline]
    fn array<const N: usize>(&mut self) -> Wire<[u8; N]> {
        let (s, tail) = self.rest.split_first_chunk::<N>().ok_or(TRUNCATED)?;
        self.rest = tail;
        Ok(*s)
    }

    fn u8(&mut self) -> Wire<u8> {
        Ok(self.array::<1>()?[0])
    }

    fn u16(&mut self) -> Wire<u16> {
        self.array().map(u16::from_be_bytes)
    }

    fn u32(&mut self) -> Wire<u32> {
        self.array().map(u32::from_be_bytes)
    }

    fn len8(&mut self) -> Wire<usize> {
        self.u8().map(usize::from)
    }

    fn len16(&mut self) -> Wire<usize> {
        self.u16().map(usize::from)
    }

    fn len32(&mut self) -> Wire<usize> {
        self.u32().map(|n| n as usize)
    }

    fn str(&mut self, n: usize) -> Wire<Item<'a>> {
        self.take(n).map(Item::Str)
    }

    fn bin(&mut self, n: usize) -> Wire<Item<'a>> {
        self.take(n).map(|_| Item::Bin)
    }

    fn ext(&mut self, n: usize) -> Wire<Item<'a>> {
        let ty = self.u8()? as i8;
        self.take(n).map(|_| Item::Ext(ty))
    }

    /// Reads the head of the item at nesting `level` (the root is 0). Inlined for what pose
    /// streams are made of (fix-sized ints, strings, maps and arrays, float64, nil and
    /// booleans); the rest, and the depth check that only bites below level 6, out of line.
    #[inline(always)]
    pub fn head(&mut self, level: u32) -> Wire<Item<'a>> {
        let (&marker, tail) = self.rest.split_first().ok_or(TRUNCATED)?;
        if level > 6 {
            return self.head_deep(level);
        }
        let item = match marker {
            0x00..=0x7f => Item::Uint(u64::from(marker)),
            0x80..=0x8f => Item::Map(u32::from(marker & 0x0f)),
            0x90..=0x9f => Item::Array(u32::from(marker & 0x0f)),
            0xa0..=0xbf => {
                let (s, after) = tail.split_at_checked(usize::from(marker & 0x1f)).ok_or(TRUNCATED)?;
                self.rest = after;
                return Ok(Item::Str(s));
            }
            0xc0 => Item::Nil,
            0xc2 => Item::Bool(false),
            0xc3 => Item::Bool(true),
            0xcb => {
                let (x, after) = tail.split_first_chunk::<8>().ok_or(TRUNCATED)?;
                self.rest = after;
                return Ok(Item::F64(f64::from_be_bytes(*x)));
            }
            0xe0..=0xff => Item::Int(i64::from(marker as i8)),
            _ => return self.head_other(),
        };
        self.rest = tail;
        Ok(item)
    }

    /// An item below level 6, where rmpv's budget (see [`MAX_DEPTH`]) runs out.
    #[cold]
    #[inline(never)]
    fn head_deep(&mut self, level: u32) -> Wire<Item<'a>> {
        let budget = MAX_DEPTH - 2 * level.min(64) as i32;
        let item = self.head_other()?;
        let need = match item {
            Item::Str(_) | Item::Ext(_) => 3,
            Item::Bin | Item::Array(_) | Item::Map(_) => 2,
            _ => 1,
        };
        if budget < need {
            return Err(WireError("nested too deeply"));
        }
        Ok(item)
    }

    /// Any head, without the depth check.
    #[inline(never)]
    fn head_other(&mut self) -> Wire<Item<'a>> {
        let marker = self.u8()?;
        let item = match marker {
            0x00..=0x7f => Item::Uint(u64::from(marker)),
            0x80..=0x8f => Item::Map(u32::from(marker & 0x0f)),
            0x90..=0x9f => Item::Array(u32::from(marker & 0x0f)),
            0xa0..=0xbf => self.str(usize::from(marker & 0x1f))?,
            0xc0 | 0xc1 => Item::Nil,
            0xc2 => Item::Bool(false),
            0xc3 => Item::Bool(true),
            0xc4 => {
                let n = self.len8()?;
                self.bin(n)?
            }
            0xc5 => {
                let n = self.len16()?;
                self.bin(n)?
            }
            0xc6 => {
                let n = self.len32()?;
                self.bin(n)?
            }
            0xc7 => {
                let n = self.len8()?;
                self.ext(n)?
            }
            0xc8 => {
                let n = self.len16()?;
                self.ext(n)?
            }
            0xc9 => {
                let n = self.len32()?;
                self.ext(n)?
            }
            0xca => Item::F32(f32::from_be_bytes(self.array()?)),
            0xcb => Item::F64(f64::from_be_bytes(self.array()?)),
            0xcc => Item::Uint(u64::from(self.u8()?)),
            0xcd => Item::Uint(u64::from(self.u16()?)),
            0xce => Item::Uint(u64::from(self.u32()?)),
            0xcf => Item::Uint(u64::from_be_bytes(self.array()?)),
            0xd0 => Item::Int(i64::from(i8::from_be_bytes(self.array()?))),
            0xd1 => Item::Int(i64::from(i16::from_be_bytes(self.array()?))),
            0xd2 => Item::Int(i64::from(i32::from_be_bytes(self.array()?))),
            0xd3 => Item::Int(i64::from_be_bytes(self.array()?)),
            0xd4 => self.ext(1)?,
            0xd5 => self.ext(2)?,
            0xd6 => self.ext(4)?,
            0xd7 => self.ext(8)?,
            0xd8 => self.ext(16)?,
            0xd9 => {
                let n = self.len8()?;
                self.str(n)?
            }
            0xda => {
                let n = self.len16()?;
                self.str(n)?
            }
            0xdb => {
                let n = self.len32()?;
                self.str(n)?
            }
            0xdc => Item::Array(self.u16()?.into()),
            0xdd => Item::Array(self.u32()?),
            0xde => Item::Map(self.u16()?.into()),
            0xdf => Item::Map(self.u32()?),
            0xe0..=0xff => Item::Int(i64::from(marker as i8)),
        };
        Ok(item)
    }

    /// Skips the children of a head just read at `level` (nothing for a non-container).
    #[inline(always)]
    pub fn finish(&mut self, item: &Item<'a>, level: u32) -> Wire<()> {
        match item.children() {
            0 => Ok(()),
            n => self.skip_children(n, level),
        }
    }

    #[inline(never)]
    fn skip_children(&mut self, n: u64, level: u32) -> Wire<()> {
        for _ in 0..n {
            self.skip(level + 1)?;
        }
        Ok(())
    }

    /// Reads a whole item at `level` and returns its head (children skipped).
    #[inline(always)]
    pub fn leaf(&mut self, level: u32) -> Wire<Item<'a>> {
        let item = self.head(level)?;
        self.finish(&item, level)?;
        Ok(item)
    }

    /// Reads a whole item at `level` as a number (ints accepted where floats are meant);
    /// `None` for anything else. The shapes msgpackr writes for pose entries are inlined.
    #[inline(always)]
    pub fn number(&mut self, level: u32) -> Wire<Option<f64>> {
        if level <= 6 {
            if let Some((&[m], tail)) = self.rest.split_first_chunk::<1>()
                && m < 0x80
            {
                self.rest = tail;
                return Ok(Some(f64::from(m)));
            }
            if let Some((&[0xcb, b0, b1, b2, b3, b4, b5, b6, b7], tail)) = self.rest.split_first_chunk::<9>() {
                self.rest = tail;
                return Ok(Some(f64::from_be_bytes([b0, b1, b2, b3, b4, b5, b6, b7])));
            }
        }
        Ok(self.leaf(level)?.number())
    }

    /// Skips a whole item at `level`. Recursive, but [`Cursor::head`] refuses items below
    /// level 7, so the recursion is at most 8 deep whatever the frame says.
    pub fn skip(&mut self, level: u32) -> Wire<()> {
        self.leaf(level).map(|_| ())
    }

    /// Reads a map's entries at `level + 1`: `f` gets each string key (`None` for other keys)
    /// and must consume exactly the one value that follows it.
    #[inline(always)]
    pub fn entries(
        &mut self,
        n: u32,
        level: u32,
        mut f: impl FnMut(Option<&'a [u8]>, &mut Self) -> Wire<()>,
    ) -> Wire<()> {
        for _ in 0..n {
            let key = match self.leaf(level + 1)? {
                Item::Str(s) => Some(s),
                _ => None,
            };
            f(key, self)?;
        }
        Ok(())
    }
}

/// The first occurrence of a map key, which is the one a linear search (and the reference
/// decoder) finds; later duplicates are skipped unread.
pub struct First<T>(pub Option<T>);

impl<T> Default for First<T> {
    fn default() -> Self {
        First(None)
    }
}

impl<T> First<T> {
    /// Reads the value at `level` with `read` unless the key was seen before.
    #[inline(always)]
    pub fn read<'a>(
        &mut self,
        cur: &mut Cursor<'a>,
        level: u32,
        read: impl FnOnce(&mut Cursor<'a>, u32) -> Wire<T>,
    ) -> Wire<()> {
        if self.0.is_some() {
            return cur.skip(level);
        }
        self.0 = Some(read(cur, level)?);
        Ok(())
    }
}
