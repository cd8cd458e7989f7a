# hacfrl run configuration: every key with its default (docs/config.md).
# Units: cells, seconds, kilograms, joules. Keys left out keep their defaults; unknown
# keys are errors. Command-line options override this file.
map:                             # where the map comes from
  kind: generated                # generated (built-in layout) | movingai (.map) | lorr (LoRR .json)
  path: ""                       # the .map or .json file for movingai / lorr (relative to the cwd)
  warehouse:                     # the generated layout (read for kind: generated)
    shelf_block_rows: 24         # shelf blocks stacked top to bottom
    shelf_block_cols: 14         # shelf blocks side by side
    shelf_block_height: 2        # rows of one block, cells
    shelf_block_width: 10        # columns of one block, cells
    aisle_width: 2               # free cells between neighbouring blocks (>= 1)
    border_width: 3              # free corridor around the blocks, cells (>= 1)
    pick_stations: 400           # pick cells spread over the shelf faces
    drop_stations: 64            # drop cells, alternately on the left and right edge
    chargers: 120                # charger cells (at most one bay per block)
    charger_bays: true           # true: chargers in bays cut into block corners over the map; false: on the edges
    charger_bay_shift: 0         # with bays: block columns each block row's bays move along from the row above's
    charger_edges: 2             # without bays, 1: chargers on the top edge; 2: half top, half bottom
    name: hac_warehouse          # map name, as reported in the results
robots: 1000                     # robots in the fleet
robot_classes:                   # robot kinds, mixed by share (a list replaces the defaults)
  - name: agv                    # unique name ([A-Za-z0-9_-]), as used by --robot-mix
    aerial: false                # drones fly over shelves (no ground conflicts)
    speed: 1                     # cells per second
    payload_capacity: 50         # kg
    battery_capacity: 36000      # J
    energy_per_cell: 25          # J per cell moved, unloaded
    energy_per_cell_per_kg: 0.5  # extra J per cell per kg carried
    energy_idle: 1               # J per second doing nothing
    energy_per_load: 40          # J per pick-up or drop-off
    charge_rate: 400             # J per second on a charger
    share: 0.6                   # relative share of the fleet (>= 0)
  - name: fast
    aerial: false
    speed: 2
    payload_capacity: 20
    battery_capacity: 36000
    energy_per_cell: 18
    energy_per_cell_per_kg: 0.5
    energy_idle: 1
    energy_per_load: 40
    charge_rate: 400
    share: 0.15
  - name: heavy
    aerial: false
    speed: 0.5
    payload_capacity: 200
    battery_capacity: 72000
    energy_per_cell: 60
    energy_per_cell_per_kg: 0.3
    energy_idle: 1
    energy_per_load: 80
    charge_rate: 800
    share: 0.15
  - name: drone
    aerial: true
    speed: 2
    payload_capacity: 5
    battery_capacity: 12000
    energy_per_cell: 30
    energy_per_cell_per_kg: 4
    energy_idle: 2
    energy_per_load: 20
    charge_rate: 300
    share: 0.1
tasks:                           # how tasks arrive
  count: 5000                    # tasks to create (Poisson) or to take from the task file
  rate: 4                        # arrivals per second (Poisson)
  payload_min: 1                 # kg
  payload_max: 40                # kg (>= payload_min)
  deadline_min: 120              # s after arrival
  deadline_max: 600              # s after arrival (>= deadline_min)
  priority_min: 0.1              # priority P is uniform in (priority_min, 1]
  share_transport: 0.5           # relative share of transport tasks
  share_pick: 0.3                # relative share of pick tasks
  share_restock: 0.2             # relative share of restock tasks
  handling_time: 2               # s to pick up, and again to drop off
  file: ""                       # LoRR instance whose task file gives the errands ("" = Poisson)
auction:                         # Phase 1: the fast auction
  r_max: 40                      # R_max, cells: bidding radius with no congestion
  c_max: 30                      # C_max: robots within R_max at which R_b reaches 0
  r_min: 6                       # cells: floor of R_b (<= r_max)
  local_radius: 5                # cells: the bid state's congestion C_i counts robots this close to the bidder
  local_c_max: 8                 # robots within local_radius at which the bid state's C_i reaches 1
  lambda1: 0.5                   # battery term of the bid (Eq. 4/9)
  lambda2: 0.25                  # queue term of the bid
  lambda3: 0.1                   # priority term of the bid
  bid_window: 0.02               # s a task collects bids after announcing
  backoff_initial: 0.25          # s before re-announcing when nobody bid
  backoff_max: 8                 # s, cap of the doubling backoff (>= backoff_initial)
  max_queue: 3                   # tasks a robot may hold besides its current one
  battery_reserve: 0.1           # fraction kept beyond trip + way to a charger
  crowd_limit: 35                # robots within crowd_radius of a task's pickup or drop above which it waits to be announced; 0 = never
  crowd_radius: 5                # cells, for crowd_limit
  crowd_wait: 2                  # s a task held back by crowd_limit waits before it looks again
reservation:                     # Phase 2: cell reservation and deadlocks
  enabled: true                  # reserve cells before entering them (false = Phase 1 only)
  window: 1                      # W: cells reserved ahead of the robot; 0 = the whole path
  deadlock_handling: true        # detect and resolve deadlocks (false = reserve only; may stall)
  probe_delay: 3                 # ticks blocked before a robot sends a deadlock probe
  delta: 4                       # cycles longer than this go to the zone's edge server
  gamma: 0.5                     # backoff of the yielding robot: gamma / P_j s
  omega1: 0.5                    # Eq. 13 battery weight
  omega2: 0.25                   # Eq. 13 queue weight
  stuck_ticks: 40                # K: ticks without progress before a livelock report
  zone_size: 32                  # side of a zone, cells; one edge server per zone
  make_way_delay: 2              # ticks waiting on an idle holder before asking it to move
  reroute: true                  # a blocked robot first plans again around the robots it senses
faults:                          # Phase 3: heartbeats, failure detection, fault injection
  heartbeats: true               # robots send heartbeats to their home zone's edge server (failure detection)
  heartbeat_period: 2            # s between a robot's heartbeats
  heartbeat_window: 6            # W: s without a heartbeat before a robot is declared failed
  adaptive_window: true          # over a lossy radio, widen W until losing all its beats has odds below 1e-6
  delay_bound: 0                 # s late on its current job before a robot is declared failed; 0 = never
  crash_fraction: 0              # share of the robots that crash
  crash_start: 60                # s, earliest crash
  crash_end: 300                 # s, latest crash (>= crash_start)
  recover_after: 0               # s after its crash a robot comes back; 0 = never
  drain_fraction: 0              # share of the robots whose battery drops to 2% in the crash window
network:                         # Phase 3: the simulated radio network
  enabled: false                 # messages travel over the simulated radio (latency, loss, range)
  latency_min: 0.05              # s, the least latency of a message
  latency_max: 0.05              # s, the greatest latency (>= latency_min)
  loss: 0                        # probability a message is lost (per hop)
  range: 0                       # R_c, cells; farther messages are relayed by the zone's edge server; 0 = unlimited
  timeout_factor: 1.2            # T_out = timeout_factor * latency_max + timeout_extra
  timeout_extra: 0.06            # s, the constant part of T_out
  partition_zone: -1             # a zone cut off from the rest for a while; -1 = none
  partition_start: 0             # s, when the partition starts
  partition_duration: 0          # s, how long it lasts
allocator: hacfrl                # hacfrl (auction) | greedy (nearest idle) | optimal (LEMON) | roundrobin (LoRR 2023)
sim:                             # simulation
  seed: 1                        # random seed
  threads: 0                     # worker threads; 0 = one per hardware thread
  duration: 0                    # s of simulated time; 0 = until every task has ended
  max_duration: 36000            # s, hard horizon when duration is 0
  battery_low: 0.25              # battery fraction below which a robot goes to charge
  rescue_after: 0                # s after a robot runs flat that its battery is swapped where it stands (it comes back full); 0 = never
  charger_crowd_limit: 20        # robots within charger_crowd_radius of a charger above which a robot going to charge passes it for a farther one; 0 = never
  charger_crowd_radius: 5        # cells, for charger_crowd_limit
  charger_clearance: 10          # cells from every charger that a robot which has charged parks (it falls back to the nearest plain cell if none is near); 0 = the nearest plain cell
  dispatch_period: 1             # s between rounds of greedy / optimal
output: results.json             # results JSON ("" = none); wall stats go to <stem>.wall.json
trace: ""                        # JSON Lines trace of every tick ("" = none)
series: ""                       # per-tick CSV series ("" = none)
