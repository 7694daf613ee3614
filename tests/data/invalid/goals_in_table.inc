world minecraft
condition fed = hunger < 10
action eat { post: fed  run: eat() }
goal fed
learn { action eat }
