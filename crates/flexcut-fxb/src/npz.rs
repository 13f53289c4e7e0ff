//! A minimal `.npz` container: an uncompressed ("stored") ZIP archive of NumPy `.npy` arrays
//! (format version 1.0, little-endian, C order), plus any other named byte members (the JSON
//! manifest). `numpy.load(path)` opens it; non-array members come back as raw bytes.
//! References: NumPy NEP 1 "A simple file format for NumPy arrays"; PKWARE APPNOTE.TXT 6.3
//! (local file header, central directory, end of central directory; no ZIP64, so members and
//! the archive stay below 4 GiB).

use std::collections::BTreeMap;

/// Element data of an array.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    F64(Vec<f64>),
    I64(Vec<i64>),
    U32(Vec<u32>),
    U8(Vec<u8>),
}

impl Data {
    fn descr(&self) -> &'static str {
        match self {
            Data::F64(_) => "<f8",
            Data::I64(_) => "<i8",
            Data::U32(_) => "<u4",
            Data::U8(_) => "|u1",
        }
    }
    pub fn len(&self) -> usize {
        match self {
            Data::F64(v) => v.len(),
            Data::I64(v) => v.len(),
            Data::U32(v) => v.len(),
            Data::U8(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn dtype(&self) -> &'static str {
        match self {
            Data::F64(_) => "float64",
            Data::I64(_) => "int64",
            Data::U32(_) => "uint32",
            Data::U8(_) => "uint8",
        }
    }
}

/// An n-dimensional array in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    pub shape: Vec<usize>,
    pub data: Data,
}

impl Array {
    pub fn f64(shape: Vec<usize>, data: Vec<f64>) -> Self {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        Self { shape, data: Data::F64(data) }
    }
    pub fn i64(shape: Vec<usize>, data: Vec<i64>) -> Self {
        Self { shape, data: Data::I64(data) }
    }
    pub fn u32(shape: Vec<usize>, data: Vec<u32>) -> Self {
        Self { shape, data: Data::U32(data) }
    }
    pub fn u8(shape: Vec<usize>, data: Vec<u8>) -> Self {
        Self { shape, data: Data::U8(data) }
    }
}

/// Serialises one array as a .npy file.
pub fn npy_bytes(a: &Array) -> Vec<u8> {
    let shape = match a.shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", a.shape[0]),
        _ => format!("({})", a.shape.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", a.data.descr(), shape);
    // pad so that magic (6) + version (2) + len (2) + header is a multiple of 64
    let total = 10 + header.len() + 1;
    let pad = (64 - total % 64) % 64;
    header.push_str(&" ".repeat(pad));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * a.data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    match &a.data {
        Data::F64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::I64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::U32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        Data::U8(v) => out.extend_from_slice(v),
    }
    out
}

/// Parses a .npy file.
pub fn parse_npy(b: &[u8]) -> Result<Array, String> {
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err("not a .npy array (bad magic)".into());
    }
    let (hlen, start) = match b[6] {
        1 => (u16::from_le_bytes([b[8], b[9]]) as usize, 10),
        2 | 3 => {
            if b.len() < 12 {
                return Err("truncated .npy header".into());
            }
            (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
        }
        v => return Err(format!(".npy version {v} is not supported")),
    };
    if b.len() < start + hlen {
        return Err("truncated .npy header".into());
    }
    let header = std::str::from_utf8(&b[start..start + hlen]).map_err(|_| "non-text .npy header")?;
    let field = |key: &str| -> Result<&str, String> {
        let k = format!("'{key}':");
        let i = header.find(&k).ok_or_else(|| format!(".npy header lacks '{key}'"))?;
        Ok(header[i + k.len()..].trim_start())
    };
    let descr = field("descr")?;
    let descr = descr.trim_start_matches('\'').split('\'').next().unwrap_or("");
    let fortran = field("fortran_order")?.starts_with("True");
    if fortran {
        return Err("Fortran-ordered arrays are not supported".into());
    }
    let sh = field("shape")?;
    let sh = &sh[sh.find('(').ok_or("bad shape")? + 1..sh.find(')').ok_or("bad shape")?];
    let shape: Vec<usize> = sh.split(',').map(|s| s.trim()).filter(|s| !s.is_empty()).map(|s| s.parse::<usize>()).collect::<Result<_, _>>().map_err(|_| "bad shape")?;
    let n: usize = shape.iter().product();
    let d = &b[start + hlen..];
    let need = |size: usize| -> Result<(), String> { if d.len() < n * size { Err(format!("truncated array data: {} bytes for {n} elements of {size} bytes", d.len())) } else { Ok(()) } };
    let data = match descr {
        "<f8" => {
            need(8)?;
            Data::F64(d[..8 * n].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
        }
        "<i8" => {
            need(8)?;
            Data::I64(d[..8 * n].chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect())
        }
        "<u4" => {
            need(4)?;
            Data::U32(d[..4 * n].chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect())
        }
        "|u1" | "<u1" => {
            need(1)?;
            Data::U8(d[..n].to_vec())
        }
        other => return Err(format!("dtype {other} is not supported")),
    };
    Ok(Array { shape, data })
}

fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    for (i, e) in t.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
        *e = c;
    }
    t
}

/// CRC-32 (IEEE 802.3, as ZIP uses).
pub fn crc32(data: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(crc_table);
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = t[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

/// Builds an uncompressed ZIP archive from named members.
pub fn zip_stored(members: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let total: usize = members.iter().map(|(n, d)| d.len() + n.len() + 100).sum();
    if total >= u32::MAX as usize {
        return Err(format!("archive of {total} bytes exceeds the 4 GiB limit of the format (write fewer output nodes)"));
    }
    let mut out = Vec::with_capacity(total);
    let mut central = Vec::new();
    for (name, data) in members {
        let crc = crc32(data);
        let offset = out.len() as u32;
        let nb = name.as_bytes();
        // local file header
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        out.extend_from_slice(&20u16.to_le_bytes()); // version needed
        out.extend_from_slice(&0u16.to_le_bytes()); // flags
        out.extend_from_slice(&0u16.to_le_bytes()); // method: stored
        out.extend_from_slice(&0u16.to_le_bytes()); // time
        out.extend_from_slice(&0x21u16.to_le_bytes()); // date 1980-01-01
        out.extend_from_slice(&crc.to_le_bytes());
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(&(nb.len() as u16).to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(nb);
        out.extend_from_slice(data);
        // central directory entry
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes()); // made by
        central.extend_from_slice(&20u16.to_le_bytes()); // needed
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0x21u16.to_le_bytes());
        central.extend_from_slice(&crc.to_le_bytes());
        central.extend_from_slice(&(data.len() as u32).to_le_bytes());
        central.extend_from_slice(&(data.len() as u32).to_le_bytes());
        central.extend_from_slice(&(nb.len() as u16).to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes()); // extra
        central.extend_from_slice(&0u16.to_le_bytes()); // comment
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attrs
        central.extend_from_slice(&0u32.to_le_bytes()); // external attrs
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(nb);
    }
    let cd_offset = out.len() as u32;
    let cd_size = central.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&cd_size.to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    Ok(out)
}

/// Reads the members of a stored ZIP archive, checking every CRC.
pub fn unzip_stored(b: &[u8]) -> Result<BTreeMap<String, Vec<u8>>, String> {
    let rd16 = |o: usize| -> Result<u16, String> { b.get(o..o + 2).map(|s| u16::from_le_bytes([s[0], s[1]])).ok_or_else(|| "truncated archive".to_string()) };
    let rd32 = |o: usize| -> Result<u32, String> { b.get(o..o + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]])).ok_or_else(|| "truncated archive".to_string()) };
    if b.len() < 22 {
        return Err("file too short to be an archive".into());
    }
    let min = b.len().saturating_sub(22 + 65535);
    let mut eocd = None;
    for o in (min..=b.len() - 22).rev() {
        if rd32(o)? == 0x0605_4b50 {
            eocd = Some(o);
            break;
        }
    }
    let eocd = eocd.ok_or("no end-of-central-directory record (truncated or not a zip archive)")?;
    let n = rd16(eocd + 10)? as usize;
    let mut p = rd32(eocd + 16)? as usize;
    let mut out = BTreeMap::new();
    for _ in 0..n {
        if rd32(p)? != 0x0201_4b50 {
            return Err("corrupt central directory".into());
        }
        let method = rd16(p + 10)?;
        let crc = rd32(p + 16)?;
        let csize = rd32(p + 20)? as usize;
        let nlen = rd16(p + 28)? as usize;
        let elen = rd16(p + 30)? as usize;
        let clen = rd16(p + 32)? as usize;
        let off = rd32(p + 42)? as usize;
        let name = String::from_utf8_lossy(b.get(p + 46..p + 46 + nlen).ok_or("truncated archive")?).to_string();
        if method != 0 {
            return Err(format!("member '{name}' is compressed (method {method}); flexcut writes and reads stored members only"));
        }
        if rd32(off)? != 0x0403_4b50 {
            return Err(format!("member '{name}': bad local header"));
        }
        let lnlen = rd16(off + 26)? as usize;
        let lelen = rd16(off + 28)? as usize;
        let start = off + 30 + lnlen + lelen;
        let data = b.get(start..start + csize).ok_or_else(|| format!("member '{name}' is truncated"))?;
        if crc32(data) != crc {
            return Err(format!("member '{name}' is corrupt (CRC mismatch)"));
        }
        out.insert(name, data.to_vec());
        p += 46 + nlen + elen + clen;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        // the standard check value of CRC-32/ISO-HDLC
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn npy_and_zip_round_trip() {
        let a = Array::f64(vec![2, 3], vec![1.0, 2.0, 3.0, 4.0, 5.5, -6.0]);
        let b = Array::u32(vec![4], vec![1, 2, 3, 4]);
        let bytes = npy_bytes(&a);
        assert_eq!((bytes.len() - 6 * 8) % 64, 0);
        assert_eq!(parse_npy(&bytes).unwrap(), a);
        let z = zip_stored(&[("a.npy".into(), bytes), ("b.npy".into(), npy_bytes(&b))]).unwrap();
        let m = unzip_stored(&z).unwrap();
        assert_eq!(parse_npy(&m["b.npy"]).unwrap(), b);
        let mut bad = z.clone();
        bad[60] ^= 0xFF;
        assert!(unzip_stored(&bad).unwrap_err().contains("CRC"));
        assert!(unzip_stored(&z[..z.len() - 30]).is_err());
    }
}
