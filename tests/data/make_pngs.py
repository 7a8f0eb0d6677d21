import struct, zlib
def chunk(t, d):
    c = struct.pack('>I', len(d)) + t + d
    return c + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
def png(w, h, depth, ctype, rows, extra=b''):
    ihdr = struct.pack('>IIBBBBB', w, h, depth, ctype, 0, 0, 0)
    raw = b''.join(b'\x00' + r for r in rows)
    return b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', ihdr) + extra + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b'')
# checker.png: 4x4 8-bit RGB
px = [
 [(255,0,0),(0,255,0),(0,0,255),(255,255,255)],
 [(255,128,0),(0,0,0),(128,128,128),(12,34,56)],
 [(255,0,0),(0,0,0),(255,0,0),(0,0,0)],
 [(0,0,0),(255,0,0),(0,0,0),(255,0,0)],
]
rows = [bytes(c for p in r for c in p) for r in px]
open('checker.png','wb').write(png(4,4,8,2,rows))
# indexed.png: 3x2, 2-bit palette, tRNS makes entry 0 transparent
plte = chunk(b'PLTE', bytes([10,20,30, 200,100,50, 0,255,0]))
trns = chunk(b'tRNS', bytes([0]))
idx = [[0,1,2],[2,1,0]]
def pack2(r):
    v = 0
    for i in range(4):
        v = (v << 2) | (r[i] if i < len(r) else 0)
    return bytes([v])
open('indexed.png','wb').write(png(3,2,2,3,[pack2(r) for r in idx], plte+trns))
# gray16.png: 2x1 16-bit grayscale
open('gray16.png','wb').write(png(2,1,16,0,[struct.pack('>HH',0x1234,0xABFF)]))
d = open('checker.png','rb').read()
open('truncated.png','wb').write(d[:len(d)//2])
open('garbage.png','wb').write(b'this is not a PNG file\n')
print(len(d))
