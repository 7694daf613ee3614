world minecraft
use "circular_a.bts"
