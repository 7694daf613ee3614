<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <ReactiveFallback>
      <close_to x="cow"/>
      <chase x="{target}"/>
      <chase x="two words"/>
    </ReactiveFallback>
  </BehaviorTree>
</root>
