#!/usr/bin/env python3
"""Writes the bad-input cases of tests/bad_inputs.sh.

usage: bad_inputs_gen.py BASE.rsw OUTDIR

Every case is derived from BASE (a small valid file made by rswenc).  Writes
OUTDIR/<group>/<case> files and OUTDIR/manifest.tsv with one line per group:
group <TAB> title <TAB> what is expected.  Chunk CRCs are recomputed after an
edit unless the case is about CRCs, so that the parser behind the CRC check
is what gets exercised.
"""
import os
import random
import struct
import sys
import zlib

SIG = b'\x8bRSW\r\n\x1a\n'


def crc(t, d):
    return zlib.crc32(t + d) & 0xffffffff


def parse(b):
    assert b[:8] == SIG
    pos, out = 8, []
    while pos < len(b):
        n = struct.unpack('>I', b[pos:pos + 4])[0]
        t = b[pos + 4:pos + 8]
        d = b[pos + 8:pos + 8 + n]
        c = struct.unpack('>I', b[pos + 8 + n:pos + 12 + n])[0]
        out.append([t, d, c, pos])
        pos += 12 + n
    return out


def chunk(t, d, c=None):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', crc(t, d) if c is None else c)


def build(chunks, sig=SIG):
    return sig + b''.join(chunk(t, d) for t, d, *_ in chunks)


def main():
    base_path, outdir = sys.argv[1], sys.argv[2]
    base = open(base_path, 'rb').read()
    C = parse(base)
    types = [c[0] for c in C]
    assert types[0] == b'HEAD' and types[-1] == b'IEND'
    head = bytearray(C[0][1])
    rnd = random.Random(2024)
    groups = []
    cur = {}

    def group(gid, title, expect):
        groups.append((gid, title, expect))
        cur['g'] = gid
        cur['n'] = 0
        os.makedirs(os.path.join(outdir, gid), exist_ok=True)

    def case(name, data):
        cur['n'] += 1
        with open(os.path.join(outdir, cur['g'], '%03d_%s' % (cur['n'], name)), 'wb') as f:
            f.write(data)

    def with_head(h, extra=None):
        cs = [list(c) for c in C]
        cs[0][1] = bytes(h)
        return build(cs)

    def head_edit(off, fmt, val):
        h = bytearray(head)
        struct.pack_into(fmt, h, off, val)
        return h

    levl_idx = [i for i, t in enumerate(types) if t == b'LEVL']
    meta_idx = [i for i, t in enumerate(types) if t == b'meta']
    channels, levels = head[9], head[18]
    nsteps = 3 * levels + 1
    steps = head[28:28 + 2 * channels * nsteps]
    tail = head[28 + 2 * channels * nsteps:]

    group('A_valid', 'the valid file itself', 'decodes; exit 0')
    case('valid', base)

    group('B_truncated', 'truncated at every byte (prefixes of length 0 .. size-1)',
          'exit 2 before the header is complete, else exit 5 (best image) or 2 with --strict')
    for n in range(len(base)):
        case('len%05d' % n, base[:n])

    group('C_bitflip', 'single-bit flips: every byte of each chunk\'s length, type and CRC '
          'fields, up to 16 payload bytes per chunk, the signature',
          'error (ECRC mostly; a damaged ancillary meta chunk is dropped and the image decodes), no crash')
    for i in range(8):
        b = bytearray(base); b[i] ^= 1 << rnd.randrange(8); case('sig%d' % i, bytes(b))
    for ci, (t, d, c, pos) in enumerate(C):
        fields = list(range(pos, pos + 8)) + list(range(pos + 8 + len(d), pos + 12 + len(d)))
        payload = list(range(pos + 8, pos + 8 + len(d)))
        if len(payload) > 16:
            payload = sorted(rnd.sample(payload, 16))
        for p in fields + payload:
            b = bytearray(base); b[p] ^= 1 << rnd.randrange(8)
            case('%s%d_at%d' % (t.decode(), ci, p), bytes(b))

    group('D_crc', 'wrong CRC-32 of each chunk in turn (CRC + 1)',
          'critical chunks: SRSW_ECRC, exit 2; the ancillary meta chunk is dropped (like PNG) and the image decodes')
    for ci, (t, d, c, pos) in enumerate(C):
        cs = [list(x) for x in C]
        out = SIG + b''.join(chunk(x[0], x[1], (crc(x[0], x[1]) + 1) & 0xffffffff if k == ci else None)
                             for k, x in enumerate(cs))
        case('%s%d' % (t.decode(), ci), out)

    group('E_dims', 'zero and huge dimensions in HEAD (CRC recomputed)',
          'ECORRUPT for 0 or > 65535, ELIMIT above max_pixels, else an error once the tiles disagree')
    for name, w, h in [('w0', 0, None), ('h0', None, 0), ('w0h0', 0, 0), ('w65535h65535', 65535, 65535),
                       ('w65536', 65536, None), ('wffffffff', 0xffffffff, None),
                       ('w16384h16384_at_limit', 16384, 16384), ('w1h1', 1, 1),
                       ('w_plus1', struct.unpack('>I', head[1:5])[0] + 1, None),
                       ('w65535h1', 65535, 1)]:
        hh = bytearray(head)
        if w is not None: struct.pack_into('>I', hh, 1, w)
        if h is not None: struct.pack_into('>I', hh, 5, h)
        case(name, with_head(hh))
    # a lossy one-channel header at the default max_pixels limit (16384^2)
    # with 16-sample tiles: what the decoder allocates before any data
    hh = bytearray(head[:28]) + steps[:2 * nsteps] + b'\0'
    struct.pack_into('>II', hh, 1, 16384, 16384)
    hh[9], hh[11], hh[19], hh[21] = 1, 0, 75, 0
    struct.pack_into('>I', hh, 22, 0xffffffff)
    case('gray_lossy_w16384h16384_at_limit', build([[b'HEAD', bytes(hh)], [b'IEND', b'']]))

    group('F_tiles_levels', 'tile size and level count inconsistent with the size and the LEVL chunks',
          'error (ECORRUPT), no crash')
    for name, t in [('tile0', 0), ('tile8', 8), ('tile15', 15), ('tile32', 32), ('tile17', 17),
                    ('tile65535', 65535), ('tile65536', 65536)]:
        case(name, with_head(head_edit(14, '>I', t)))
    # levels byte changed without resizing the step table
    for lv in (levels - 1 if levels else 1, levels + 1, 17, 255):
        case('levels%d_unresized' % lv, with_head(head_edit(18, 'B', lv)))
    # levels changed and the step table resized to match (HEAD parses)
    nb = tail[0]
    for lv in (levels + 1, max(levels - 1, 0), 16):
        per = []
        for c in range(channels):
            s = steps[2 * nsteps * c:2 * nsteps * (c + 1)]
            det, ll = s[:-2], s[-2:]
            det = (det + det[-6:] * 16)[:6 * lv] if lv > levels else det[:6 * lv]
            per.append(det + ll)
        nbounds = lv + 2 if nb else 0
        bounds = (tail[1:] + tail[-4:] * 20)[:4 * nbounds]
        hh = bytearray(head[:28]) + b''.join(per) + bytes([nbounds]) + bounds
        hh[18] = lv
        case('levels%d_resized' % lv, with_head(hh))
    # one channel fewer, header resized: the coded data no longer matches
    if channels > 1:
        hh = bytearray(head[:28]) + steps[:2 * nsteps * (channels - 1)] + tail
        hh[9] = channels - 1
        hh[11] = 0
        case('channels_minus1_resized', with_head(hh))

    group('G_levl_table', 'LEVL tile tables whose lengths point outside the chunk or the file',
          'ECORRUPT / ECRC / ETRUNCATED, no crash')
    li = levl_idx[0]
    t, d, c, pos = C[li]
    ntiles = (len(d) - 1)  # upper bound; real count from the table below
    # count tiles: 1 + 8*nt + sum(len) == len(d)
    nt = 1
    while True:
        tot = 1 + 8 * nt + sum(struct.unpack('>I', d[1 + 8 * k:5 + 8 * k])[0] for k in range(nt))
        if tot == len(d):
            break
        nt += 1
        assert nt < 10000
    def levl_case(name, nd, fixcrc=True, idx=li, length=None):
        cs = [list(x) for x in C]
        cs[idx][1] = bytes(nd)
        out = SIG + b''.join(chunk(x[0], x[1], None if (fixcrc or k != idx) else x[2])
                             for k, x in enumerate(cs))
        if length is not None:
            p = 8 + sum(12 + len(x[1]) for x in cs[:idx])
            out = out[:p] + struct.pack('>I', length) + out[p + 4:]
        case(name, out)
    dd = bytearray(d); struct.pack_into('>I', dd, 1, 0xffffffff); levl_case('tile0_len_ffffffff', dd)
    dd = bytearray(d); struct.pack_into('>I', dd, 1, len(d)); levl_case('tile0_len_chunklen', dd)
    dd = bytearray(d); struct.pack_into('>I', dd, 1, struct.unpack('>I', d[1:5])[0] + 1); levl_case('tile0_len_plus1', dd)
    dd = bytearray(d); struct.pack_into('>I', dd, 1 + 8 * (nt - 1), 0x7fffffff); levl_case('last_tile_len_7fffffff', dd)
    if nt > 1:
        l0, l1 = struct.unpack('>I', d[1:5])[0], struct.unpack('>I', d[9:13])[0]
        dd = bytearray(d); struct.pack_into('>I', dd, 1, l0 + 1); struct.pack_into('>I', dd, 9, l1 - 1)
        levl_case('tile0_plus1_tile1_minus1', dd)
        # same with the tile CRCs recomputed: segments decode from shifted bytes
        off = 1 + 8 * nt
        segs = []
        for k in range(nt):
            lk = struct.unpack('>I', dd[1 + 8 * k:5 + 8 * k])[0]
            segs.append(bytes(dd[off:off + lk])); off += lk
        for k in range(nt):
            struct.pack_into('>I', dd, 5 + 8 * k, zlib.crc32(segs[k]) & 0xffffffff)
        levl_case('tile0_plus1_tile1_minus1_tilecrc_fixed', dd)
    dd = bytearray(d); dd[0] = 1; levl_case('segment_index_1_first', dd)
    dd = bytearray(d); dd[0] = 200; levl_case('segment_index_200', dd)
    levl_case('chunk_length_7fffffff', d, length=0x7fffffff)
    levl_case('chunk_length_ffffffff', d, length=0xffffffff)
    levl_case('chunk_length_0', d, length=0)
    levl_case('levl_empty_payload', b'')
    levl_case('levl_index_only', d[:1])
    # all tiles zero-length (CRC 0): segments decode from no bytes
    dd = bytearray(d[:1 + 8 * nt])
    for k in range(nt):
        struct.pack_into('>II', dd, 1 + 8 * k, 0, 0)
    levl_case('all_tiles_empty', dd)
    # random segment bytes with valid tile and chunk CRCs
    for r in range(8):
        segs = [bytes(rnd.getrandbits(8) for _ in range(rnd.randrange(0, 80))) for _ in range(nt)]
        dd = bytearray(d[:1])
        for s in segs:
            dd += struct.pack('>II', len(s), zlib.crc32(s) & 0xffffffff)
        dd += b''.join(segs)
        levl_case('random_segments%d' % r, dd, idx=levl_idx[r % len(levl_idx)])

    group('H_structure', 'duplicate, missing or misplaced chunks', 'ECORRUPT (or a truncated decode), no crash')
    def chunks_case(name, seq, tail=b''):
        case(name, build(seq) + tail)
    cs = [list(x) for x in C]
    chunks_case('two_HEAD', [cs[0]] + cs)
    chunks_case('HEAD_again_at_end', cs[:-1] + [cs[0]] + cs[-1:])
    chunks_case('no_HEAD', cs[1:])
    chunks_case('no_IEND', cs[:-1])
    chunks_case('IEND_after_HEAD', [cs[0], cs[-1]] + cs[1:])
    chunks_case('IEND_twice', cs + [cs[-1]])
    if len(levl_idx) >= 2:
        sw = list(cs); a, b = levl_idx[0], levl_idx[1]; sw[a], sw[b] = sw[b], sw[a]
        chunks_case('LEVL_0_1_swapped', sw)
        chunks_case('LEVL_1_missing', [x for k, x in enumerate(cs) if k != levl_idx[1]])
    chunks_case('LEVL_0_duplicated', cs[:levl_idx[0] + 1] + [cs[levl_idx[0]]] + cs[levl_idx[0] + 1:])
    chunks_case('LEVL_last_duplicated', cs[:-1] + [cs[levl_idx[-1]]] + cs[-1:])
    chunks_case('only_LEVL_0', cs[:levl_idx[0] + 1])
    chunks_case('no_LEVL', [x for x in cs if x[0] != b'LEVL'])
    if meta_idx:
        chunks_case('meta_before_HEAD', [cs[meta_idx[0]]] + [x for k, x in enumerate(cs) if k != meta_idx[0]])
        chunks_case('meta_after_IEND', cs + [cs[meta_idx[0]]])
        chunks_case('meta_between_LEVL', cs[:levl_idx[0] + 1] + [cs[meta_idx[0]]] + cs[levl_idx[0] + 1:])
    chunks_case('garbage_after_IEND', cs, bytes(rnd.getrandbits(8) for _ in range(100)))
    chunks_case('IEND_nonzero_length', cs[:-1] + [[b'IEND', b'\0\0\0\0']])
    case('empty_file', b'')
    case('signature_only', SIG)
    case('signature_and_IEND', SIG + chunk(b'IEND', b''))
    case('png_signature', b'\x89PNG\r\n\x1a\n' + base[8:])

    group('I_unknown', 'unknown chunks, critical (XXXX) and ancillary (xxxx), bad type bytes, broken meta',
          'critical: EUNSUPPORTED; ancillary, and broken or oversized meta: skipped, decodes; bad type bytes: ECORRUPT')
    def insert_after(k, t, d):
        return build(cs[:k + 1] + [[t, d]] + cs[k + 1:])
    case('XXXX_after_HEAD', insert_after(0, b'XXXX', b'hello'))
    case('XXXX_before_IEND', insert_after(len(cs) - 2, b'XXXX', b''))
    case('xxxx_after_HEAD', insert_after(0, b'xxxx', b'hello' * 50))
    case('xxxx_between_LEVL', insert_after(levl_idx[0], b'xxxx', b''))
    case('xxxx_before_HEAD', build([[b'xxxx', b'abc']] + cs))
    case('xxxx_huge_length_truncated', build(cs[:1]) + struct.pack('>I', 0x7ffffff0) + b'xxxx' + b'abc')
    case('type_nul_bytes', insert_after(0, b'\0\0\0\0', b''))
    case('type_digits', insert_after(0, b'LE1L', b''))
    case('meta_bad_zlib', insert_after(0, b'meta', b'\x04\x05Title' + b'not zlib data'))
    case('meta_name_too_long', insert_after(0, b'meta', b'\x04\xffTitle'))
    case('meta_empty', insert_after(0, b'meta', b''))
    case('meta_truncated_zlib', insert_after(0, b'meta', b'\x04\x01T' + zlib.compress(b'x' * 1000)[:10]))
    case('meta_kind_99', insert_after(0, b'meta', b'\x63\x01T' + zlib.compress(b'payload')))
    bomb = zlib.compress(b'\0' * (80 << 20), 9)
    case('meta_zlib_bomb_80MB', insert_after(0, b'meta', b'\x04\x01T' + bomb))
    small_bomb = zlib.compress(b'\0' * (8 << 20), 9)
    case('meta_zlib_8MB', insert_after(0, b'meta', b'\x04\x01T' + small_bomb))
    case('meta_300_chunks', build(cs[:1] + [[b'meta', b'\x04\x01T' + zlib.compress(b'v')]] * 300 + cs[1:]))

    group('J_version', 'wrong format version in HEAD (CRC recomputed)', 'SRSW_EVERSION, exit 2')
    for v in (0, 2, 255):
        case('version%d' % v, with_head(head_edit(0, 'B', v)))

    group('K_head_fields', 'other HEAD fields out of range (CRC recomputed)', 'ECORRUPT / EUNSUPPORTED')
    for name, off, fmt, val in [('channels0', 9, 'B', 0), ('channels5', 9, 'B', 5), ('depth0', 10, 'B', 0),
                                ('depth17', 10, 'B', 17), ('depth1', 10, 'B', 1), ('depth16', 10, 'B', 16),
                                ('colour2', 11, 'B', 2), ('colour0', 11, 'B', 0), ('filter0', 12, 'B', 0),
                                ('filter2', 12, 'B', 2), ('coords2', 13, 'B', 2), ('coords_flipped', 13, 'B', head[13] ^ 1),
                                ('quality101', 19, 'B', 101), ('rho_minus128', 20, 'B', 0x80), ('flags2', 21, 'B', 2),
                                ('flags0_bounded', 21, 'B', 0), ('max_error_65536', 22, '>I', 65536),
                                ('max_error_minus2', 22, '>I', 0xfffffffe), ('reserved1', 26, 'B', 1),
                                ('step_exp31', 28, '>H', 31 << 11), ('step_max', 28, '>H', (30 << 11) | 2047),
                                ('step_zero', 28, '>H', 0)]:
        case(name, with_head(head_edit(off, fmt, val)))
    case('nbounds1', with_head(bytes(head[:28 + 2 * channels * nsteps]) + b'\x01' + b'\0\0\0\0'))
    case('bounds_negative', with_head(bytes(head[:-4]) + b'\xff\xff\xff\xf0'))
    case('head_length_600', with_head(bytes(head) + b'\0' * (600 - len(head))))
    case('head_empty', with_head(b''))
    case('head_short', with_head(bytes(head[:20])))

    group('L_random', 'random bytes after a valid signature (40 cases, 1..3000 bytes)', 'ECORRUPT mostly, no crash')
    for r in range(40):
        n = rnd.choice([1, 4, 8, 12, 40, 200, 1000, 3000])
        case('rand%02d_%d' % (r, n), SIG + bytes(rnd.getrandbits(8) for _ in range(n)))

    group('M_random_chunks', 'valid HEAD, then random LEVL payloads/tables with valid CRCs (30 cases)',
          'ECORRUPT / ETRUNCATED, no crash')
    for r in range(30):
        seq = [cs[0]]
        for k in range(rnd.randrange(1, 5)):
            dd = bytes([k if rnd.random() < 0.8 else rnd.randrange(256)])
            ntr = nt if rnd.random() < 0.8 else rnd.randrange(0, 2 * nt + 1)
            segs = [bytes(rnd.getrandbits(8) for _ in range(rnd.randrange(0, 60))) for _ in range(ntr)]
            for s in segs:
                ln = len(s) if rnd.random() < 0.9 else rnd.getrandbits(32)
                dd += struct.pack('>II', ln, zlib.crc32(s) & 0xffffffff)
            dd += b''.join(segs)
            seq.append([b'LEVL', dd])
        if rnd.random() < 0.5:
            seq.append([b'IEND', b''])
        case('chunks%02d' % r, build(seq))

    with open(os.path.join(outdir, 'manifest.tsv'), 'w') as f:
        for g in groups:
            f.write('\t'.join(g) + '\n')


if __name__ == '__main__':
    main()
