# Called by scripts/record-traci-fixtures: records a busy step of SUMO 1.28 (20
# taxis, 10 passengers; the controller's subscriptions) through a loopback proxy.
import os, socket, struct, subprocess, sys, tempfile, threading, time
root = sys.argv[1]
site = [p for p in sys.path if p.endswith("site-packages")][0]
sumo_home = os.path.join(site, "sumo")
out = os.path.join(root, "tests", "fixtures", "traci")
import traci

def free_port():
    s = socket.socket(); s.bind(("127.0.0.1", 0)); p = s.getsockname()[1]; s.close(); return p

def recv_msg(s):
    head = b""
    while len(head) < 4:
        c = s.recv(4 - len(head))
        if not c: return None
        head += c
    n = struct.unpack("!i", head)[0] - 4
    body = b""
    while len(body) < n:
        c = s.recv(n - len(body))
        if not c: return None
        body += c
    return head + body

tmp = tempfile.mkdtemp()
routes = os.path.join(tmp, "r.rou.xml")
edges = ["A0A1", "B1B2", "C2C3", "D3D4", "E4E5", "F5F6", "G6G7", "H7H8", "I8I9", "B0C0"]
with open(routes, "w") as f:
    f.write('<routes>\n<vType id="taxi" vClass="taxi"><param key="has.taxi.device" value="true"/></vType>\n')
    for i in range(20):
        f.write('<vehicle id="taxi%d" type="taxi" depart="0" departPos="%d"><route edges="%s"/></vehicle>\n'
                % (i, 10 + 20 * (i // 10), edges[i % 10]))
    for i in range(10):
        f.write('<person id="p%d" depart="%d" departPos="%d"><ride from="%s" to="%s" lines="taxi"/></person>\n'
                % (i, i, 50 + 10 * i, edges[(i + 3) % 10], edges[(i + 6) % 10]))
    f.write("</routes>\n")
sumo_port, proxy_port = free_port(), free_port()
env = dict(os.environ, SUMO_HOME=sumo_home)
child = subprocess.Popen([os.path.join(sumo_home, "bin", "sumo"), "-n", os.path.join(root, "nets", "grid10.net.xml"),
    "-r", routes, "--device.taxi.dispatch-algorithm", "traci", "--device.taxi.idle-algorithm", "randomCircling",
    "--no-step-log", "--seed", "1", "--remote-port", str(sumo_port)], env=env, stdout=subprocess.DEVNULL)

exchanges = []
def proxy():
    ls = socket.socket(); ls.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    ls.bind(("127.0.0.1", proxy_port)); ls.listen(1)
    client, _ = ls.accept()
    for _ in range(100):
        try:
            up = socket.create_connection(("127.0.0.1", sumo_port)); break
        except OSError:
            time.sleep(0.05)
    while True:
        req = recv_msg(client)
        if req is None: break
        up.sendall(req)
        rep = recv_msg(up)
        exchanges.append((req, rep))
        if rep is None: break
        client.sendall(rep)
    client.close(); up.close()

t = threading.Thread(target=proxy, daemon=True); t.start()
time.sleep(0.2)
traci.init(port=proxy_port)
# time, departed and arrived vehicles, departed and arrived persons (backend::observe::SIM_VARS)
traci.simulation.subscribe([0x66, 0x74, 0x7a, 0x25, 0x27])
traci.simulationStep()
for i in range(20):
    traci.vehicle.subscribe("taxi%d" % i, [0x50, 0x56, 0x69, 0x40])
for _ in range(5):
    traci.simulationStep()
step_ix = len(exchanges) - 1
traci.vehicle.getTaxiFleet(-1); fleet_ix = len(exchanges) - 1
traci.close()
child.wait(timeout=10)
for i, name in {step_ix: "step_20_taxis", fleet_ix: "taxi_fleet_all"}.items():
    req, rep = exchanges[i]
    with open(os.path.join(out, name + ".request.bin"), "wb") as f: f.write(req)
    with open(os.path.join(out, name + ".reply.bin"), "wb") as f: f.write(rep)
    print(name, len(req), len(rep), rep.hex()[:120])
