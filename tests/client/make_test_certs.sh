#!/bin/sh
# Makes throwaway certificates for the TLS tests in OUTDIR: a CA (ca.crt), a server certificate it signed for
# 127.0.0.1 / localhost (server.crt, server.key), a client certificate it signed (client.crt, client.key),
# and an unrelated CA with its own client certificate (other-ca.crt, other-client.crt, other-client.key).
# Valid for 2 days; never use them for anything else.
set -eu
out=$1
mkdir -p "$out"
cd "$out"
ca() { openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=$1" -keyout "$2.key" -out "$2.crt" 2>/dev/null; }
# leaf NAME CN CA EXTENSIONS
leaf() {
  openssl req -newkey rsa:2048 -nodes -subj "/CN=$2" -keyout "$1.key" -out "$1.csr" 2>/dev/null
  printf '%s\n' "$4" >"$1.ext"
  openssl x509 -req -in "$1.csr" -CA "$3.crt" -CAkey "$3.key" -CAcreateserial -days 2 -extfile "$1.ext" \
    -out "$1.crt" 2>/dev/null
}
ca "pace test CA" ca
ca "unrelated CA" other-ca
leaf server localhost ca "subjectAltName=IP:127.0.0.1,DNS:localhost
extendedKeyUsage=serverAuth"
leaf client rover ca "extendedKeyUsage=clientAuth"
leaf other-client rover other-ca "extendedKeyUsage=clientAuth"
echo "test certificates in $out"
